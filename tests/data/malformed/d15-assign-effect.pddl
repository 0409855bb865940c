(define (domain fuel)
  (:predicates (ready ?a))
  (:functions (fuel ?a))
  (:action refuel :parameters (?a) :effect (assign (fuel ?a) 10)))
