; Put block a into the goal zone, which block b occupies: no placement of a there is free
; until b is set aside, which the engine finds by pricing the skeletons in the scene each
; earlier action leaves (pick a, place a fails to bind; pick b, place b, pick a, place a binds).
(define (problem blocked-region)
  (:domain pick-and-place)
  (:objects a b table_top goal_zone side p-a p-b)
  (:init
    (block a) (block b)
    (region table_top) (region goal_zone) (region side)
    (placeable a goal_zone)
    (placeable b side)
    (pose a p-a) (at-pose a p-a)
    (pose b p-b) (at-pose b p-b)
    (hand-empty)
    (= (total-cost) 0))
  (:goal (in-region a goal_zone))
  (:metric minimize (total-cost)))
