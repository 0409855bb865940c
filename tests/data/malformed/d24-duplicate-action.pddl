(define (domain blocks)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (holding ?x - block))
  (:action pick
    :parameters (?x - block)
    :precondition (clear ?x)
    :effect (holding ?x))
  (:action pick
    :parameters (?y - block)
    :effect (holding ?y))
)
