; A three-block tower: a on b on c. b must go onto c before a goes onto b (a block with
; something on it is `covered` and cannot be picked).
(define (problem stack)
  (:domain pick-and-place)
  (:objects a b c table_top p-a p-b p-c)
  (:init
    (block a) (block b) (block c)
    (region table_top)
    (placeable a table_top) (placeable b table_top)
    (stackable a b) (stackable b c)
    (pose a p-a) (at-pose a p-a)
    (pose b p-b) (at-pose b p-b)
    (pose c p-c) (at-pose c p-c)
    (hand-empty)
    (= (total-cost) 0))
  (:goal (and (on a b) (on b c)))
  (:metric minimize (total-cost)))
