; PDDLStream discrete_tamp example, default problem.
; Transcribed from caelan/pddlstream at commit 2c7d6f514b07ed018e18710192aa0f91c2e70ee2:
;   examples/discrete_tamp/run.py        pddlstream_from_tamp() -- the init and goal lists
;   examples/discrete_tamp/primitives.py get_shift_one_problem(n_blocks=2, n_poses=9),
;                                        the problem main() builds (INITIAL_CONF = [0, -1])
; This file is a transcription of that problem's objects, initial facts and goal into
; plain PDDL, written for this project; it is not PDDLStream code.
; Domain: ../shared/corpora/pddlstream/examples/discrete_tamp/domain.pddl (discrete-tamp)
; Streams: ../shared/corpora/pddlstream/examples/discrete_tamp/stream.pddl
;
; Shift one: b0 sits at x=0, b1 at x=1; the goal puts b0 where b1 starts, so b1 has to be
; moved out of the way first. The free poses x=2..8 ([2 0] .. [8 0]) are not init facts:
; PDDLStream hands them out through the sample-pose stream. Kin, CFree and the Distance
; costs come from the inverse-kinematics / test-cfree streams and the distance function.
; q100 ([100 100]) is a constant of the domain, so it is not declared again below.
(define (problem discrete-tamp-shift-one)
  (:domain discrete-tamp)
  (:objects
    b0 b1   ; the two blocks ('b0', 'b1')
    p0      ; pose [0 0]: where b0 starts
    p1      ; pose [1 0]: where b1 starts, and b0's goal pose
    q0      ; conf [0 -1]: INITIAL_CONF, the robot's start
  )
  (:init
    (CanMove)
    (Conf q100)
    (Conf q0)
    (AtConf q0)
    (HandEmpty)
    (= (total-cost) 0)
    (Block b0)
    (Block b1)
    ; known_poses = initial block poses + goal poses ([0 0], [1 0], [1 0]; the last two
    ; are the same array object, so one Pose fact for p1)
    (Pose p0)
    (Pose p1)
    (AtPose b0 p0)
    (AtPose b1 p1))
  (:goal (and (AtPose b0 p1)))
  ; PDDLStream's solve() minimises total-cost (the domain's move/pick/place increase it)
  (:metric minimize (total-cost)))
