(define (stream unbound)
  (:stream inverse-kinematics
    :inputs (?b ?p)
    :domain (and (pose ?b ?p) (grasp ?b ?g))
    :outputs (?q)
    :certified (kin ?b ?p ?g ?q)))
