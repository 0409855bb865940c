; The shipped shelf scene (problems/shelf/scene.toml) as the planner sees it in its first
; iteration: the soup can is not located, the ghost target stands at p-soup_can, and the
; cereal box and tea box are the occluders whose removal could expose it.
(define (problem shelf-hidden-soup)
  (:domain object-search)
  (:objects soup_can cereal_box tea_box shelf_left
            p-soup_can p-cereal_box p-tea_box)
  (:init
    (target soup_can)
    (pickable soup_can) (pickable cereal_box) (pickable tea_box)
    (occluder cereal_box) (occluder tea_box)
    (region shelf_left)
    (located cereal_box) (located tea_box)
    (pose soup_can p-soup_can) (at-pose soup_can p-soup_can)
    (pose cereal_box p-cereal_box) (at-pose cereal_box p-cereal_box)
    (pose tea_box p-tea_box) (at-pose tea_box p-tea_box)
    (hand-empty)
    (= (total-cost) 0))
  (:goal (held soup_can))
  (:metric minimize (total-cost)))
