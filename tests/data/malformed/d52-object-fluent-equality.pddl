(define (domain f)
  (:predicates (moved ?t))
  (:functions (location ?t))
  (:action go :parameters (?t ?p) :precondition (= (location ?t) ?p) :effect (moved ?t)))
