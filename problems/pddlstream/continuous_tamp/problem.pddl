; PDDLStream continuous_tamp example, default problem ("tight", 2 blocks).
; Transcribed from caelan/pddlstream at commit 2c7d6f514b07ed018e18710192aa0f91c2e70ee2:
;   examples/continuous_tamp/run.py        create_problem() (hand_empty=False,
;                                          manipulate_cost=1.) -- the init and goal lists;
;                                          initialize() defaults: --problem tight --number 2
;   examples/continuous_tamp/primitives.py tight(n_blocks=2, n_goals=2, n_robots=1),
;                                          REGIONS, INITIAL_CONF, GOAL_CONF
; This file is a transcription of that problem's objects, initial facts and goal into
; plain PDDL, written for this project; it is not PDDLStream code.
; Domain: ../shared/corpora/pddlstream/examples/continuous_tamp/domain.pddl (continuous-tamp)
; Streams: ../shared/corpora/pddlstream/examples/continuous_tamp/stream.pddl
;
; One robot r0, blocks A and B (2 wide) on the ground region grey = (-10, 10); both must
; end up in region red = (5, 10), which has room for both only side by side ("tight"),
; and r0 must return to its start conf. Block poses in red, grasps, IK confs, motions,
; CFree/Contain tests and the Dist costs all come from the streams. No stove region
; exists in this problem, so there are no Stove facts and nothing to cook.
(define (problem continuous-tamp-tight)
  (:domain continuous-tamp)
  (:objects
    r0        ; robot 'r0'
    A B       ; blocks 'A', 'B' (BLOCK_WIDTH = BLOCK_HEIGHT = 2)
    grey      ; region 'grey' (GROUND_NAME): x interval (-10, 10)
    red       ; region 'red' (GOAL_NAME): x interval (5, 10)
    p-A-init  ; pose [0 0]: A's initial pose
    p-B-init  ; pose [-3 0]: B's initial pose (-(BLOCK_WIDTH + 1) * 1)
    q0        ; conf [-5 6]: INITIAL_CONF = [-5, CARRY_Y + 1], also GOAL_CONF
  )
  (:init
    (= (Cost) 1.0)
    (= (total-cost) 0)
    ; Placeable for every block and environment region (grey); red is added by the goal loop
    (Placeable A grey)
    (Placeable B grey)
    (Block A)
    (Pose A p-A-init)
    (AtPose A p-A-init)
    (Block B)
    (Pose B p-B-init)
    (AtPose B p-B-init)
    ; from the goal_regions loop: each goal region is a Region and Placeable for its block
    (Region red)
    (Placeable A red)
    (Region red)
    (Placeable B red)
    ; robots
    (Robot r0)
    (CanMove r0)
    (Conf q0)
    (AtConf r0 q0)
    (HandEmpty r0))
  ; The Python goal is And(Or(In A red), Or(In B red), AtConf r0 q0); each Or has a
  ; single disjunct, written here as the atom itself.
  (:goal (and (In A red)
              (In B red)
              (AtConf r0 q0)))
  ; PDDLStream's solve() minimises total-cost (move adds Dist, pick/place add Cost)
  (:metric minimize (total-cost)))
