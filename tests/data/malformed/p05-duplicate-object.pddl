(define (problem p1)
  (:domain blocks)
  (:objects a b c
             b)
  (:init (clear a))
  (:goal (on a b)))
