; Streams for domain.pddl, declared under our own names and bound to the built-ins in
; config.toml's [streams] table.
(define (stream bin-carrier)
  (:stream grasps
    :inputs (?x)
    :domain (box ?x)
    :outputs (?how)
    :certified (hold-way ?x ?how))

  (:stream spots-in-bin
    :inputs (?x ?bin)
    :domain (and (box ?x) (bin ?bin))
    :outputs (?where)
    :certified (and (spot ?x ?where) (inside ?x ?where ?bin)))

  (:stream arm-for
    :inputs (?x ?where ?how)
    :domain (and (spot ?x ?where) (hold-way ?x ?how))
    :outputs (?arm)
    :certified (and (reach ?x ?where ?how ?arm) (arm-conf ?arm)))

  (:stream is-inside
    :inputs (?x ?where ?bin)
    :domain (and (spot ?x ?where) (bin ?bin))
    :certified (inside ?x ?where ?bin))

  (:stream plan-motion
    :inputs (?q1 ?q2)
    :domain (and (arm-conf ?q1) (arm-conf ?q2))
    :fluents (lies carrying)
    :outputs (?t)
    :certified (way ?q1 ?t ?q2))

  (:function (arm-effort ?q) (arm-conf ?q)))
