; Five blocks in two towers rebuilt into one.
(define (problem blocksworld-p02-towers)
  (:domain blocksworld)
  (:objects a b c d e - block)
  (:init (ontable a) (on b a) (clear b)
         (ontable c) (on d c) (on e d) (clear e)
         (handempty))
  (:goal (and (on a b) (on b c) (on c d) (on d e))))
