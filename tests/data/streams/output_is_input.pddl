(define (stream loop)
  (:stream sample-pose
    :inputs (?b ?p)
    :domain (and (block ?b) (pose ?b ?p))
    :outputs (?p)
    :certified (pose ?b ?p)))
