(define (stream tamp-pick-place)
  (:predicate (grasp-collides ?g ?b ?p)
    (and (grasp ?b ?g) (pose ?b ?p)))
  (:function (travel-distance ?q1 ?q2) (and (conf ?q1) (conf ?q2))))
