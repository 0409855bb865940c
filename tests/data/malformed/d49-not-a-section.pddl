(define (domain d)
  (:predicates (on ?x ?y))
  clear)
