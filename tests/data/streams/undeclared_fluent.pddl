(define (stream tamp-pick-place)
  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (and (conf ?q1) (conf ?q2))
    :fluents (at-pose at-grasp)
    :outputs (?t)
    :certified (motion ?q1 ?t ?q2))
  (:function (travel-distance ?q1 ?q2) (and (conf ?q1) (conf ?q2))))
