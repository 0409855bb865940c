(define (domain)
  (:predicates (clear ?x)))
