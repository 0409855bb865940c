(define (stream tamp-pick-place)
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :outputs (?g)
    :certified (grasp-of ?b ?g))
  (:function (travel-distance ?q1 ?q2) (and (conf ?q1) (conf ?q2))))
