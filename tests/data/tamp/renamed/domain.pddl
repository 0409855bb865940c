; A robot carries boxes into bins. Written from docs/tamp.md alone: no predicate,
; action or function name is shared with domains/pick-and-place.
(define (domain bin-carrier)
  (:requirements :strips :derived-predicates :existential-preconditions :action-costs)
  (:predicates
    ; static facts of the problem
    (box ?x) (bin ?b) (may-go ?x ?b)
    ; certified by the streams
    (hold-way ?x ?how) (spot ?x ?where) (arm-conf ?q)
    (reach ?x ?where ?how ?arm) (inside ?x ?where ?bin) (way ?q1 ?t ?q2)
    ; fluents
    (carrying ?x ?how) (gripper-free) (lies ?x ?where)
    ; derived
    (in-bin ?x ?bin))
  (:functions (total-cost) (arm-effort ?q))

  (:action grab
    :parameters (?x ?where ?how ?arm)
    :precondition (and (box ?x) (reach ?x ?where ?how ?arm) (lies ?x ?where) (gripper-free))
    :effect (and (carrying ?x ?how) (not (lies ?x ?where)) (not (gripper-free))
                 (increase (total-cost) (arm-effort ?arm))))

  (:action drop
    :parameters (?x ?how ?bin ?where ?arm)
    :precondition (and (carrying ?x ?how) (may-go ?x ?bin) (inside ?x ?where ?bin)
                       (reach ?x ?where ?how ?arm))
    :effect (and (lies ?x ?where) (gripper-free) (not (carrying ?x ?how))
                 (increase (total-cost) (arm-effort ?arm))))

  (:derived (in-bin ?x ?bin)
    (exists (?where) (and (inside ?x ?where ?bin) (lies ?x ?where)))))
