(define (domain blocks)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (holding ?x - block))
  (:action pick
    :parameters (?x - block)
    :precondition (and (clear ?x) (preference p1 (holding ?x)))
    :effect (holding ?x))
)
