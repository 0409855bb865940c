; Streams of domains/tamp-pick-place: samplers for poses and grasps, inverse kinematics,
; a motion planner, a reachability test, a collision test predicate and the travel cost.
(define (stream tamp-pick-place)
  ; A stable pose for block ?b inside region ?r.
  (:stream sample-pose
    :inputs (?b ?r)
    :domain (placeable ?b ?r)
    :outputs (?p)
    :certified (and (pose ?b ?p) (contained ?b ?p ?r)))

  ; A grasp of block ?b (a gripper pose relative to the block).
  (:stream sample-grasp
    :inputs (?b)
    :domain (block ?b)
    :outputs (?g)
    :certified (grasp ?b ?g))

  ; An arm configuration holding ?b with grasp ?g at pose ?p. The configuration fact
  ; itself comes from the rule below.
  (:stream inverse-kinematics
    :inputs (?b ?p ?g)
    :domain (and (pose ?b ?p) (grasp ?b ?g))
    :outputs (?q)
    :certified (kin ?b ?p ?g ?q))

  ; A collision-free trajectory between two configurations, given where the blocks are.
  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (and (conf ?q1) (conf ?q2))
    :fluents (at-pose)
    :outputs (?t)
    :certified (and (traj ?t) (motion ?q1 ?t ?q2)))

  ; Whether the mobile base can bring the arm to ?q.
  (:stream test-reachable
    :inputs (?q)
    :domain (conf ?q)
    :certified (reachable ?q))

  ; Every configuration solving an IK problem is a configuration.
  (:rule
    :inputs (?b ?p ?g ?q)
    :domain (kin ?b ?p ?g ?q)
    :certified (conf ?q))

  ; Used negated (through unsafe-traj), so optimistically false.
  (:predicate (traj-collides ?t ?b ?p)
    (and (traj ?t) (pose ?b ?p)))

  ; Joint-space path length of a move.
  (:function (travel-distance ?q1 ?q2)
    (and (conf ?q1) (conf ?q2))))
