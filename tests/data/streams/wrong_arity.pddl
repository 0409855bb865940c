(define (stream tamp-pick-place)
  (:stream sample-pose
    :inputs (?b ?r)
    :domain (placeable ?b ?r)
    :outputs (?p)
    :certified (and (pose ?p) (contained ?b ?p ?r)))
  (:function (travel-distance ?q1 ?q2) (and (conf ?q1) (conf ?q2))))
