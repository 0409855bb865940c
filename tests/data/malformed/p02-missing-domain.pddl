(define (problem p1)
  (:objects a b)
  (:init (clear a))
  (:goal (on a b)))
