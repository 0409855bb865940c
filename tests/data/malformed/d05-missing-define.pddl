(domain blocks
  (:predicates (clear ?x)))
