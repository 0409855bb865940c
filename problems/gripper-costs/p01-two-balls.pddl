; Two balls from the hall to the lab; the direct corridor is long, the way through the
; store is shorter in total.
(define (problem gripper-costs-p01-two-balls)
  (:domain gripper-costs)
  (:objects hall store lab - room
            ball1 ball2 - ball
            left right - gripper)
  (:init (robot-at hall)
         (ball-at ball1 hall) (ball-at ball2 hall)
         (free left) (free right)
         (= (distance hall lab) 10) (= (distance lab hall) 10)
         (= (distance hall store) 3) (= (distance store hall) 3)
         (= (distance store lab) 4) (= (distance lab store) 4)
         (= (distance hall hall) 0) (= (distance store store) 0) (= (distance lab lab) 0)
         (= (total-cost) 0))
  (:goal (and (ball-at ball1 lab) (ball-at ball2 lab)))
  (:metric minimize (total-cost)))
