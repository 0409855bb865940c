(define (domain blocks)
  (:requirements :strips :typing)
  (:types block place)
  (:constants table - place)
  (:predicates (on ?x - block ?y - block) (clear ?x - block))
  (:action put-down
    :parameters (?x - block)
    :precondition (clear ?x)
    :effect (on ?x table)))
