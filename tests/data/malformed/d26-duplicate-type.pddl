(define (domain t)
  (:requirements :typing)
  (:types truck place - object truck - place))
