; Object search under partial observability (the Imagine-TAMP paper's shelf and tabletop
; tasks). The target's pose is a hypothesis, the ghost target at the most likely particle of
; the belief; a detect of the target is priced by its best viewpoint's visibility and reach
; effort (view-cost), picks and places by the arm effort of their IK solutions (effort).
;
; Each planning iteration builds a problem from the current scene hypothesis: observed
; objects are `located`; `pickable` marks the target and the occluders whose removal could
; expose it; `occluder` marks the latter, which may be placed in a `region` out of the way.
; An object no grasp reaches as things stand is `constrained`; each `option` to clear it is a
; set of objects that `blocks` it where they rest now, and a pick of it waits until every
; object of one of its options has been moved.
; Continuous values (poses, grasps, configurations, viewpoints) come from the streams of
; streams/object-search.pddl; arm motions between consecutive actions are refined by the
; plan-motion stream and are not part of the symbolic skeleton.
(define (domain object-search)
  (:requirements :strips :negative-preconditions :existential-preconditions
                 :derived-predicates :action-costs)
  (:predicates
    ; Static facts of the problem.
    (target ?o)
    (occluder ?o)
    (pickable ?o)
    (region ?r)
    (constrained ?o)
    (option ?o ?k)
    (blocks ?b ?p ?o ?k)
    ; Certified by streams.
    (pose ?o ?p)
    (grasp ?o ?g)
    (conf ?q)
    (kin ?o ?p ?g ?q)
    (placement ?o ?r ?p)
    (view ?o ?p ?v)
    (cfree ?o ?p ?o2 ?p2)
    (motion ?q1 ?t ?q2)
    ; Fluents.
    (at-pose ?o ?p)
    (holding ?o ?g)
    (hand-empty)
    (located ?o)
    (held ?o)
    ; Derived.
    (unsafe-pose ?o ?p)
    (option-blocked ?o ?k)
    (graspable ?o))
  (:functions
    (total-cost)
    (view-cost ?o ?p ?v)
    (effort ?q))

  ; Look for the target from viewpoint ?v; the target must not be known yet.
  (:action detect
    :parameters (?o ?p ?v)
    :precondition (and (target ?o) (at-pose ?o ?p) (view ?o ?p ?v) (hand-empty)
                       (not (located ?o)))
    :effect (and (located ?o)
                 (increase (total-cost) (view-cost ?o ?p ?v))))

  (:action pick
    :parameters (?o ?p ?g ?q)
    :precondition (and (pickable ?o) (located ?o) (at-pose ?o ?p) (kin ?o ?p ?g ?q)
                       (hand-empty) (graspable ?o))
    :effect (and (holding ?o ?g) (held ?o) (not (at-pose ?o ?p)) (not (hand-empty))
                 (increase (total-cost) (effort ?q))))

  ; Put an occluder down somewhere it no longer hides anything.
  (:action place
    :parameters (?o ?g ?r ?p ?q)
    :precondition (and (occluder ?o) (holding ?o ?g) (placement ?o ?r ?p)
                       (kin ?o ?p ?g ?q) (not (unsafe-pose ?o ?p)))
    :effect (and (at-pose ?o ?p) (hand-empty) (not (holding ?o ?g))
                 (increase (total-cost) (effort ?q))))

  ; An object rests in the way of this option of clearing ?o.
  (:derived (option-blocked ?o ?k)
    (exists (?b ?p) (and (blocks ?b ?p ?o ?k) (at-pose ?b ?p))))

  ; A grasp of ?o is within reach: nothing is known to block it, or one option is clear.
  (:derived (graspable ?o)
    (or (not (constrained ?o))
        (exists (?k) (and (option ?o ?k) (not (option-blocked ?o ?k))))))

  ; A placement is unsafe when it collides with an object resting where it rests now.
  (:derived (unsafe-pose ?o ?p)
    (exists (?o2 ?p2) (and (pose ?o ?p) (at-pose ?o2 ?p2) (not (cfree ?o ?p ?o2 ?p2))))))
