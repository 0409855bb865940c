(define (domain fuel)
  (:requirements :strips)
  (:predicates (ready ?a))
  (:functions (fuel ?a))
  (:action fly
    :parameters (?a)
    :precondition (ready ?a)
    :effect (and (not (ready ?a)) (decrease (fuel ?a) 1))))
