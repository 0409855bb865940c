; Streams of domains/object-search, each bound by name to the built-in of the same name
; (see `imagine-tamp streams`). Values: ?g grasps, ?p poses, ?q arm configurations, ?v
; viewpoints (a camera pose with the configuration that reaches it), ?t trajectories.
(define (stream object-search)
  ; Top and side grasps of a box or cylinder, best first.
  (:stream sample-grasp
    :inputs (?o)
    :domain (pickable ?o)
    :outputs (?g)
    :certified (grasp ?o ?g))

  ; Stable, collision-free poses of ?o inside region ?r.
  (:stream sample-placement
    :inputs (?o ?r)
    :domain (and (occluder ?o) (region ?r))
    :outputs (?p)
    :certified (and (pose ?o ?p) (placement ?o ?r ?p)))

  ; A collision-free arm configuration holding ?o with grasp ?g at pose ?p.
  (:stream inverse-kinematics
    :inputs (?o ?p ?g)
    :domain (and (pose ?o ?p) (grasp ?o ?g))
    :outputs (?q)
    :certified (and (kin ?o ?p ?g ?q) (conf ?q)))

  ; Reachable camera viewpoints aimed at ?o at ?p (frontal grid on a shelf, hemisphere
  ; elsewhere), best visibility first.
  (:stream sample-viewpoint
    :inputs (?o ?p)
    :domain (and (target ?o) (pose ?o ?p))
    :outputs (?v)
    :certified (view ?o ?p ?v))

  ; Whether ?o at ?p is clear of ?o2 at ?p2.
  (:stream test-cfree
    :inputs (?o ?p ?o2 ?p2)
    :domain (and (pose ?o ?p) (pose ?o2 ?p2))
    :certified (cfree ?o ?p ?o2 ?p2))

  ; A collision-free arm trajectory between two configurations, given where objects rest.
  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (and (conf ?q1) (conf ?q2))
    :fluents (at-pose holding)
    :outputs (?t)
    :certified (motion ?q1 ?t ?q2))

  ; c_view: visibility of the target from ?v in the scene hypothesis, with reach effort.
  (:function (view-cost ?o ?p ?v)
    (view ?o ?p ?v))

  ; d_opt: normalised joint displacement from the current configuration to ?q.
  (:function (effort ?q)
    (conf ?q)))
