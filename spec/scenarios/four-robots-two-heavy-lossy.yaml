name: four-robots-two-heavy-lossy
description: >
  The same mission over a channel that delays each copy up to 1 tick and loses up to 1.
  Two heavy boxes for four robots: two pairs must form, and a third robot must never join one.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2, speed: 2}
  - {id: r3, strength: 3}
boxes:
  - {id: b0, weight: 4, distance: 4, search: [1, 3]}
  - {id: b1, weight: 4, distance: 3, search: [1, 2]}
channel:
  delay: [0, 1]
  loss_budget: 1
simulation:
  ticks: 400
  loss_probability: 0.2
