(define (domain blocks)
  (:requirements :strips :typing)
  (:types block place)
  (:predicates (on ?x - block ?y - block) (clear ?x - block))
  (:action put-down
    :parameters (?x - block ?p - place)
    :precondition (clear ?x)
    :effect (on ?x ?p)))
