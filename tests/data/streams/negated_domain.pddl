(define (stream negation)
  (:stream sample-grasp
    :inputs (?b)
    :domain (and (block ?b) (not (holding ?b ?b)))
    :outputs (?g)
    :certified (grasp ?b ?g)))
