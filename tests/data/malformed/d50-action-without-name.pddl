(define (domain d)
  (:predicates (on ?x ?y))
  (:action :parameters (?x) :effect (on ?x ?x)))
