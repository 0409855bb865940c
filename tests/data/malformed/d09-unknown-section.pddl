(define (domain blocks)
  (:requirements :strips)
  (:predicate (clear ?x))
  (:action pick :parameters (?x) :effect (not (clear ?x))))
