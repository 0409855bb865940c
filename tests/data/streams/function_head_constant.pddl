(define (stream costs)
  (:function (travel-distance ?q1 q-home)
    (and (conf ?q1))))
