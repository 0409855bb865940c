(define (stream unbound)
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :outputs (?g)
    :certified (and (grasp ?b ?g) (conf ?q))))
