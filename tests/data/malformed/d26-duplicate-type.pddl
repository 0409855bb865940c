(define (domain t)
  (:requirements :typing)
  (:types truck - vehicle vehicle - object truck - vehicle))
