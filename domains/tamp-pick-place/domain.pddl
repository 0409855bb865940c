; Pick-and-place task and motion planning with one arm, in the PDDLStream style: the
; continuous values (block poses, grasps, arm configurations, trajectories) are objects
; produced by the streams of streams/tamp-pick-place.pddl, and the static facts about them
; (which configuration reaches which grasp at which pose, which trajectory joins which two
; configurations) are certified by those streams.
(define (domain tamp-pick-place)
  (:requirements :strips :negative-preconditions :existential-preconditions
                 :derived-predicates :action-costs)
  (:predicates
    ; Static facts: problem objects and stream outputs.
    (block ?b)
    (region ?r)
    (placeable ?b ?r)
    (pose ?b ?p)
    (grasp ?b ?g)
    (conf ?q)
    (traj ?t)
    (kin ?b ?p ?g ?q)
    (motion ?q1 ?t ?q2)
    (contained ?b ?p ?r)
    (reachable ?q)
    ; A test evaluated by a stream: does trajectory ?t hit block ?b resting at pose ?p?
    (traj-collides ?t ?b ?p)
    ; Fluents.
    (at-conf ?q)
    (at-pose ?b ?p)
    (holding ?b ?g)
    (hand-empty)
    (can-move)
    ; Derived.
    (in-region ?b ?r)
    (unsafe-traj ?t))
  (:functions (total-cost))

  ; Moves are alternated with manipulation so that the search does not chain moves.
  (:action move
    :parameters (?q1 ?t ?q2)
    :precondition (and (motion ?q1 ?t ?q2) (reachable ?q2) (at-conf ?q1) (can-move)
                       (not (unsafe-traj ?t)))
    :effect (and (at-conf ?q2) (not (at-conf ?q1)) (not (can-move))
                 (increase (total-cost) (travel-distance ?q1 ?q2))))

  (:action pick
    :parameters (?b ?p ?g ?q)
    :precondition (and (kin ?b ?p ?g ?q) (at-conf ?q) (at-pose ?b ?p) (hand-empty))
    :effect (and (holding ?b ?g) (can-move)
                 (not (at-pose ?b ?p)) (not (hand-empty))
                 (increase (total-cost) 1)))

  (:action place
    :parameters (?b ?p ?g ?q)
    :precondition (and (kin ?b ?p ?g ?q) (at-conf ?q) (holding ?b ?g))
    :effect (and (at-pose ?b ?p) (hand-empty) (can-move)
                 (not (holding ?b ?g))
                 (increase (total-cost) 1)))

  (:derived (in-region ?b ?r)
    (exists (?p) (and (contained ?b ?p ?r) (at-pose ?b ?p))))

  ; A trajectory is unsafe when it sweeps through a block where that block now rests.
  (:derived (unsafe-traj ?t)
    (exists (?b ?p) (and (traj ?t) (at-pose ?b ?p) (traj-collides ?t ?b ?p)))))
