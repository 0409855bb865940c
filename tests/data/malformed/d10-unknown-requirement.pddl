(define (domain blocks)
  (:requirements :strips :negated-preconditions)
  (:predicates (clear ?x)))
