(define (domain blocks)
  (:predicates (clear ?x)))
