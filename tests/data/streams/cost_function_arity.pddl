(define (stream tamp-pick-place)
  (:function (travel-distance ?q)
    (conf ?q)))
