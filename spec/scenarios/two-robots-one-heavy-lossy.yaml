name: two-robots-one-heavy-lossy
description: >
  The same mission over a channel that delays each copy up to 1 tick and loses up to 1.
  The smallest team that needs help: two equal robots and one box neither can push alone.
  Both pick the box, both find it heavy, and the higher id helps the lower one (D29).
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 4, search: [1, 2]}
channel:
  delay: [0, 1]
  loss_budget: 1
simulation:
  ticks: 400
  loss_probability: 0.2
