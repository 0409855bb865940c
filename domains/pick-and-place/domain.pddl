; Pick and place with one arm, for imagine-tamp's TAMP engine (docs/tamp.md). Objects rest
; at poses; the arm picks one with a grasp at a configuration that inverse kinematics finds,
; and puts it down inside a placement region or on top of another object. Arm motions between
; the actions' configurations are refined by the plan-motion stream and are not part of the
; symbolic skeleton.
;
; Continuous values (poses, grasps, configurations) come from the streams of
; streams/pick-and-place.pddl; whether an object at a pose lies inside a region, or rests on
; another, is certified by test streams, so the goal can be judged on the poses the executor
; reports after execution.
(define (domain pick-and-place)
  (:requirements :strips :negative-preconditions :existential-preconditions
                 :derived-predicates :action-costs)
  (:predicates
    ; Static facts of the problem.
    (block ?b)              ; a movable object
    (region ?r)             ; a placement region of the scene
    (placeable ?b ?r)       ; ?b may be put down in ?r
    (stackable ?b ?s)       ; ?b may be put on top of ?s
    (single ?r)             ; region ?r holds one object at a time
    ; Certified by streams.
    (pose ?b ?p)
    (grasp ?b ?g)
    (conf ?q)
    (kin ?b ?p ?g ?q)
    (contained ?b ?p ?r)
    (supported ?b ?p ?s ?ps)
    (motion ?q1 ?t ?q2)     ; plan-motion's: the refiner calls it between actions
    ; Fluents.
    (at-pose ?b ?p)
    (holding ?b ?g)
    (hand-empty)
    ; Derived.
    (in-region ?b ?r)
    (on ?b ?s)
    (covered ?s)
    (full ?r))
  (:functions
    (total-cost)
    (effort ?q))

  (:action pick
    :parameters (?b ?p ?g ?q)
    :precondition (and (block ?b) (kin ?b ?p ?g ?q) (at-pose ?b ?p) (hand-empty)
                       (not (covered ?b)))
    :effect (and (holding ?b ?g) (not (at-pose ?b ?p)) (not (hand-empty))
                 (increase (total-cost) (effort ?q))))

  ; Put ?b down in region ?r (unless ?r holds one object and has one already).
  (:action place
    :parameters (?b ?g ?r ?p ?q)
    :precondition (and (holding ?b ?g) (contained ?b ?p ?r) (kin ?b ?p ?g ?q)
                       (not (full ?r)))
    :effect (and (at-pose ?b ?p) (hand-empty) (not (holding ?b ?g))
                 (increase (total-cost) (effort ?q))))

  ; Put ?b down on top of ?s, which rests at ?ps with nothing on it.
  (:action stack
    :parameters (?b ?g ?s ?ps ?p ?q)
    :precondition (and (holding ?b ?g) (supported ?b ?p ?s ?ps) (at-pose ?s ?ps)
                       (not (covered ?s)) (kin ?b ?p ?g ?q))
    :effect (and (at-pose ?b ?p) (hand-empty) (not (holding ?b ?g))
                 (increase (total-cost) (effort ?q))))

  (:derived (in-region ?b ?r)
    (exists (?p) (and (contained ?b ?p ?r) (at-pose ?b ?p))))

  (:derived (on ?b ?s)
    (exists (?p ?ps) (and (supported ?b ?p ?s ?ps) (at-pose ?b ?p) (at-pose ?s ?ps))))

  ; A one-object region with something resting inside it: test-contained judges the objects
  ; at their known poses, so a region a blocker fills is full from the start and the search
  ; moves the blocker before anything goes in.
  (:derived (full ?r)
    (and (single ?r) (exists (?o ?p) (and (at-pose ?o ?p) (contained ?o ?p ?r)))))

  ; Something rests on ?s.
  (:derived (covered ?s)
    (exists (?b ?p ?ps) (and (supported ?b ?p ?s ?ps) (at-pose ?b ?p) (at-pose ?s ?ps)))))
