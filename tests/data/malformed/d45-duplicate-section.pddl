(define (domain d)
  (:predicates (on ?x ?y))
  (:predicates (clear ?x)))
