; PDDLStream pybullet/kuka example, default problem.
; Transcribed from caelan/pddlstream at commit 2c7d6f514b07ed018e18710192aa0f91c2e70ee2:
;   examples/pybullet/kuka/run.py  pddlstream_from_problem() -- the init and goal lists,
;                                  for the world load_world() builds
; The geometry behind the values (URDF sizes, stable_z, is_placement, get_body_name) is
; from PDDLStream's pybullet_tools submodule, caelan/ss-pybullet; the submodule's pinned
; commit d536384dca2c890bbbdb5c14f07a3b7580201d8a was not available, so it was read at
; ss-pybullet 8e4cb823b9bc83fcc85cfa6a99faac4b47742f72.
; This file is a transcription of that problem's objects, initial facts and goal into
; plain PDDL, written for this project; it is not PDDLStream code.
; Domain: ../shared/corpora/pddlstream/examples/pybullet/kuka/domain.pddl (pick-and-place)
; Streams: ../shared/corpora/pddlstream/examples/pybullet/kuka/stream.pddl
;
; A KUKA iiwa14 arm (Drake URDF, fixed base at the origin), a 2 m x 2 m floor, a sink
; at x=-0.5 and a stove at x=+0.5 (0.25 x 0.25 x 0.05 each), and two movable blocks
; standing on the floor: celery at y=+0.5 and radish at y=-0.5. Goal: celery cooked
; (clean it on the sink, then cook it on the stove) and the arm back at its start conf.
; Poses on the sink/stove, grasps, IK confs and trajectories, and the collision tests
; come from the streams. The domain has no costs, so there is no metric.
(define (problem kuka-cook-celery)
  (:domain pick-and-place)
  (:objects
    q0         ; BodyConf(robot, get_configuration(robot)): the arm's 7 joint values at
               ; load, [0 0 0 0 0 0 0]
    floor      ; body 1, models/short_floor.urdf (box 2 x 2 x 0.1, top face at z=0)
    sink       ; body 2, models/sink.urdf, pose ((-0.5 0 0), identity rotation)
    stove      ; body 3, models/stove.urdf, pose ((0.5 0 0), identity rotation)
    celery     ; body 4, BLOCK_URDF (block_for_pick_and_place_mid_size: 0.06 x 0.075 x 0.2)
    radish     ; body 5, SMALL_BLOCK_URDF (block_for_pick_and_place: 0.06 x 0.06 x 0.2)
    p-celery   ; BodyPose(celery): ((0 0.5 z) (0 0 0 1)), z = stable_z(celery, floor) ~ 0.1
    p-radish   ; BodyPose(radish): ((0 -0.5 z) (0 0 0 1)), z = stable_z(radish, floor) ~ 0.1
  )
  (:init
    (CanMove)
    (Conf q0)
    (AtConf q0)
    (HandEmpty)
    ; movable bodies: celery, radish; fixed bodies: floor, sink, stove
    (Graspable celery)
    (Pose celery p-celery)
    (AtPose celery p-celery)
    (Stackable celery floor)
    (Supported celery p-celery floor)   ; is_placement holds only for the floor
    (Stackable celery sink)
    (Stackable celery stove)
    (Graspable radish)
    (Pose radish p-radish)
    (AtPose radish p-radish)
    (Stackable radish floor)
    (Supported radish p-radish floor)
    (Stackable radish sink)
    (Stackable radish stove)
    ; fixed bodies whose URDF name contains 'sink' / 'stove' (the floor's is 'flat_terrain')
    (Sink sink)
    (Stove stove))
  (:goal (and (AtConf q0)
              (Cooked celery))))
