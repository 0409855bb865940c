(define (problem p1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a)))
