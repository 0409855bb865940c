(define (stream twice)
  (:stream sample-grasp
    :inputs (?b) :domain (block ?b) :outputs (?g) :certified (grasp ?b ?g))
  (:stream sample-grasp
    :inputs (?b) :domain (block ?b) :outputs (?h) :certified (grasp ?b ?h)))
