(define (domain blocks)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (holding ?x - block))
  (:action pick
    :parameters (?x - block)
    :precondition (at start (clear ?x))
    :effect (holding ?x))
)
