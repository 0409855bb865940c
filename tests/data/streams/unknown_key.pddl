(define (stream bad-key)
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :output (?g)
    :certified (grasp ?b ?g)))
