(define (domain d)
  (:requirements :strips :derived-predicates)
  (:predicates (on ?x ?y) (above ?x ?y))
  (:derived (above ?x) (on ?x ?x)))
