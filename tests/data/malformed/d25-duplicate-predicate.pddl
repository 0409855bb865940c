(define (domain blocks)
  (:predicates (clear ?x)
               (on ?x ?y)
               (clear ?y ?z)))
