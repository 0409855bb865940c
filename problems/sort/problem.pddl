; Sort four cans by kind: the red ones into red_bin, the blue ones into blue_bin. Every order
; of the four pick-and-place pairs is a skeleton of the same length; the `effort` cost stream
; prices each action by the arm's joint displacement from where the previous one left it, so
; the order that moves the arm least wins.
(define (problem sort)
  (:domain pick-and-place)
  (:objects red1 red2 blue1 blue2 red_bin blue_bin p-red1 p-red2 p-blue1 p-blue2)
  (:init
    (block red1) (block red2) (block blue1) (block blue2)
    (region red_bin) (region blue_bin)
    (placeable red1 red_bin) (placeable red2 red_bin)
    (placeable blue1 blue_bin) (placeable blue2 blue_bin)
    (pose red1 p-red1) (at-pose red1 p-red1)
    (pose red2 p-red2) (at-pose red2 p-red2)
    (pose blue1 p-blue1) (at-pose blue1 p-blue1)
    (pose blue2 p-blue2) (at-pose blue2 p-blue2)
    (hand-empty)
    (= (total-cost) 0))
  (:goal (and (in-region red1 red_bin) (in-region red2 red_bin)
              (in-region blue1 blue_bin) (in-region blue2 blue_bin)))
  (:metric minimize (total-cost)))
