(define (domain t)
  (:requirements :typing)
  (:types place)
  (:constants home work - place home - place))
