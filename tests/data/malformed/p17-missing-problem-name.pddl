(define (problem)
  (:domain blocks)
  (:goal (and)))
