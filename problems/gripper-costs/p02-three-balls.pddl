; Three balls spread over two rooms, all to be brought to the lab.
(define (problem gripper-costs-p02-three-balls)
  (:domain gripper-costs)
  (:objects hall store lab - room
            ball1 ball2 ball3 - ball
            left right - gripper)
  (:init (robot-at lab)
         (ball-at ball1 hall) (ball-at ball2 store) (ball-at ball3 hall)
         (free left) (free right)
         (= (distance hall lab) 10) (= (distance lab hall) 10)
         (= (distance hall store) 3) (= (distance store hall) 3)
         (= (distance store lab) 4) (= (distance lab store) 4)
         (= (distance hall hall) 0) (= (distance store store) 0) (= (distance lab lab) 0)
         (= (total-cost) 0))
  (:goal (and (ball-at ball1 lab) (ball-at ball2 lab) (ball-at ball3 lab)))
  (:metric minimize (total-cost)))
