(define (domain blocks)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (holding ?x - block))
  (:action stack
    :parameters (?x - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (on ?x ?y))
)
