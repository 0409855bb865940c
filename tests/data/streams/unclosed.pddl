(define (stream unclosed)
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b
    :outputs (?g)
    :certified (grasp ?b ?g)))
