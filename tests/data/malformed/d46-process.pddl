(define (domain d)
  (:predicates (on ?x ?y))
  (:process heat :parameters () :precondition (and) :effect (and)))
