(define (stream with-optimizer)
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :outputs (?g)
    :certified (grasp ?b ?g))
  (:optimizer solver
    (:variables (?q) :graph (conf ?q))))
