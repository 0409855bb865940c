(define (domain open)
  (:requirements :strips)
  (:predicates (at ?x ?p))
  (:action go-home
    :parameters (?x ?p)
    :precondition (at ?x ?p)
    :effect (and (not (at ?x ?p)) (at ?x home))))
