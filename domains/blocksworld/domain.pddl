; Blocks world with types: a single arm stacks blocks into towers on a table.
(define (domain blocksworld)
  (:requirements :strips :typing)
  (:types block)
  (:predicates
    (on ?top - block ?below - block)  ; ?top rests directly on ?below
    (ontable ?b - block)
    (clear ?b - block)                ; nothing rests on ?b and the arm is not holding it
    (holding ?b - block)
    (handempty))

  (:action pick-up
    :parameters (?b - block)
    :precondition (and (clear ?b) (ontable ?b) (handempty))
    :effect (and (holding ?b)
                 (not (ontable ?b)) (not (clear ?b)) (not (handempty))))

  (:action put-down
    :parameters (?b - block)
    :precondition (holding ?b)
    :effect (and (ontable ?b) (clear ?b) (handempty)
                 (not (holding ?b))))

  (:action stack
    :parameters (?b - block ?onto - block)
    :precondition (and (holding ?b) (clear ?onto))
    :effect (and (on ?b ?onto) (clear ?b) (handempty)
                 (not (holding ?b)) (not (clear ?onto))))

  (:action unstack
    :parameters (?b - block ?from - block)
    :precondition (and (on ?b ?from) (clear ?b) (handempty))
    :effect (and (holding ?b) (clear ?from)
                 (not (on ?b ?from)) (not (clear ?b)) (not (handempty)))))
