; Put block a into the goal zone, which block b occupies. The zone holds one object
; (`single`), and test-contained finds b inside it where it starts, so the zone is `full`
; until b is set aside: the search puts pick b, place b first. (Without `single` the engine
; finds the same plan by pricing: pick a, place a fails to bind, since no placement of a in
; the zone is free.)
(define (problem blocked-region)
  (:domain pick-and-place)
  (:objects a b table_top goal_zone side p-a p-b)
  (:init
    (block a) (block b)
    (region table_top) (region goal_zone) (region side)
    (single goal_zone)
    (placeable a goal_zone)
    (placeable b side)
    (pose a p-a) (at-pose a p-a)
    (pose b p-b) (at-pose b p-b)
    (hand-empty)
    (= (total-cost) 0))
  (:goal (in-region a goal_zone))
  (:metric minimize (total-cost)))
