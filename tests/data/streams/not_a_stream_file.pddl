(define (domain looks-like-a-domain)
  (:predicates (block ?b)))
