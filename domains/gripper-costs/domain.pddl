; A two-handed robot carries balls between rooms. Driving costs the distance between the
; rooms; picking up and dropping cost one each.
(define (domain gripper-costs)
  (:requirements :strips :typing :action-costs)
  (:types room ball gripper)
  (:predicates
    (robot-at ?r - room)
    (ball-at ?b - ball ?r - room)
    (free ?g - gripper)
    (carrying ?b - ball ?g - gripper))
  (:functions
    (total-cost)
    (distance ?from - room ?to - room))

  (:action move
    :parameters (?from - room ?to - room)
    :precondition (robot-at ?from)
    :effect (and (robot-at ?to) (not (robot-at ?from))
                 (increase (total-cost) (distance ?from ?to))))

  (:action pick
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (ball-at ?b ?r) (robot-at ?r) (free ?g))
    :effect (and (carrying ?b ?g) (not (ball-at ?b ?r)) (not (free ?g))
                 (increase (total-cost) 1)))

  (:action drop
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (carrying ?b ?g) (robot-at ?r))
    :effect (and (ball-at ?b ?r) (free ?g) (not (carrying ?b ?g))
                 (increase (total-cost) 1))))
