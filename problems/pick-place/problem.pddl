; Move block a from the table into the goal zone. `a`, `table_top` and `goal_zone` name the
; scene's object and regions; `p-a` is a value object, bound in config.toml to the pose a
; rests at when the run starts.
(define (problem pick-place)
  (:domain pick-and-place)
  (:objects a table_top goal_zone p-a)
  (:init
    (block a)
    (region table_top) (region goal_zone)
    (placeable a table_top) (placeable a goal_zone)
    (pose a p-a) (at-pose a p-a)
    (hand-empty)
    (= (total-cost) 0))
  (:goal (in-region a goal_zone))
  (:metric minimize (total-cost)))
