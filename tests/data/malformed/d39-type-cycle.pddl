(define (domain t)
  (:requirements :typing)
  (:types a - b b - a))
