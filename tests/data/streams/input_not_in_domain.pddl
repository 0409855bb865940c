(define (stream unconstrained)
  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (conf ?q1)
    :outputs (?t)
    :certified (motion ?q1 ?t ?q2)))
