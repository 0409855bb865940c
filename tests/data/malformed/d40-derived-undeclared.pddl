(define (domain d)
  (:requirements :strips :derived-predicates)
  (:predicates (on ?x ?y))
  (:derived (above ?x ?y) (on ?x ?y)))
