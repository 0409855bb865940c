(define (domain blocks)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (holding ?x - block))
  (:action stack
    :parameters (?x - block ?y - block ?x - block)
    :effect (on ?x ?y))
)
