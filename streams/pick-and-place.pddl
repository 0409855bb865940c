; Streams of domains/pick-and-place, each bound by name to the built-in of the same name
; (`imagine-tamp streams --config problems/pick-place/config.toml` lists them). Values: ?g
; grasps, ?p poses, ?q arm configurations.
(define (stream pick-and-place)
  ; Top and side grasps of a box or cylinder, best first.
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :outputs (?g)
    :certified (grasp ?b ?g))

  ; Stable, collision-free poses of ?b inside region ?r.
  (:stream sample-placement
    :inputs (?b ?r)
    :domain (placeable ?b ?r)
    :outputs (?p)
    :certified (and (pose ?b ?p) (contained ?b ?p ?r)))

  ; Stable, collision-free poses of ?b on top of ?s resting at ?ps.
  (:stream sample-stacking
    :inputs (?b ?s ?ps)
    :domain (and (stackable ?b ?s) (pose ?s ?ps))
    :outputs (?p)
    :certified (and (pose ?b ?p) (supported ?b ?p ?s ?ps)))

  ; A collision-free arm configuration holding ?b with grasp ?g at pose ?p.
  (:stream inverse-kinematics
    :inputs (?b ?p ?g)
    :domain (and (pose ?b ?p) (grasp ?b ?g))
    :outputs (?q)
    :certified (and (kin ?b ?p ?g ?q) (conf ?q)))

  ; Whether ?b at ?p rests inside ?r: judges known poses (an object where it starts, where
  ; the executor reports it), so the goal is judged on the world and a one-object region
  ; filled by another object is known to be full.
  (:stream test-contained
    :inputs (?b ?p ?r)
    :domain (and (pose ?b ?p) (region ?r))
    :certified (contained ?b ?p ?r))

  ; Whether ?b at ?p rests on ?s at ?ps.
  (:stream test-supported
    :inputs (?b ?p ?s ?ps)
    :domain (and (stackable ?b ?s) (pose ?b ?p) (pose ?s ?ps))
    :certified (supported ?b ?p ?s ?ps))

  ; A collision-free arm trajectory between two configurations, given where objects rest.
  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (and (conf ?q1) (conf ?q2))
    :fluents (at-pose holding)
    :outputs (?t)
    :certified (motion ?q1 ?t ?q2))

  ; d_opt: normalised joint displacement from the current configuration to ?q.
  (:function (effort ?q)
    (conf ?q)))
