(define (domain t)
  (:requirements :strips)
  (:predicates (at ?x ?y))
  (:durative-action fly
    :parameters (?p ?a ?b)
    :duration (= ?duration 5)
    :condition (at start (at ?p ?a))
    :effect (at end (at ?p ?b))))
