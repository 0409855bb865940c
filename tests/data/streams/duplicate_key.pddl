(define (stream twice)
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :inputs (?b)
    :outputs (?g)
    :certified (grasp ?b ?g)))
