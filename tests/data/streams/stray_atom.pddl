(define (stream stray)
  (:predicate (traj-collides ?t ?b ?p)
    (and (traj ?t) (pose ?b ?p))) : TODO more conditions
)
