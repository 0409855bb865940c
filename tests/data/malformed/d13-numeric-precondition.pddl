(define (domain fuel)
  (:requirements :strips :typing)
  (:types plane)
  (:predicates (ready ?a - plane))
  (:functions (fuel ?a - plane))
  (:action fly
    :parameters (?a - plane)
    :precondition (and (ready ?a) (> (fuel ?a) 0))
    :effect (not (ready ?a))))
