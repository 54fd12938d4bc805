name: three-robots-partial-fault-lossy
description: >
  The same mission over a channel that delays each copy up to 1 tick and loses up to 1.
  Helping instead of replacing: r2 loses half its strength while pushing a light box. It stays
  in the team, asks for help (request type fault), and pushes on together with its helper.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 3, search: [1, 2]}
  - {id: b1, weight: 2, distance: 3, search: [1, 2]}
  - {id: b2, weight: 2, distance: 6, search: [1, 2]}
faults:
  - {robot: r2, kind: partial, strength: 1, at: 6}
channel:
  delay: [0, 1]
  loss_budget: 1
simulation:
  ticks: 400
  loss_probability: 0.2
