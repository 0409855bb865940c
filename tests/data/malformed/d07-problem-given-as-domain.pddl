(define (problem p1)
  (:domain blocks)
  (:goal (and)))
