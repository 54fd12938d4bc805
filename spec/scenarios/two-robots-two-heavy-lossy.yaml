name: two-robots-two-heavy-lossy
description: >
  The same mission over a channel that delays each copy up to 1 tick and loses up to 1.
  Two robots, two heavy boxes of equal priority: each robot takes a box and asks for help, and
  neither is idle to answer. The higher id stops waiting after psi and helps the lower (D29);
  under Parker's suppression both would wait until lambda, give up together, and start again.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 3, search: [1, 2]}
  - {id: b1, weight: 3, distance: 3, search: [1, 2]}
channel:
  delay: [0, 1]
  loss_budget: 1
simulation:
  ticks: 400
  loss_probability: 0.2
