(define (domain t)
  (:requirements :typing :durative-actions)
  (:predicates (clear ?x)))
