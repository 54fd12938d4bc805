name: two-robots-two-heavy
description: >
  Two robots, two heavy boxes of equal priority: each robot takes a box and asks for help, and
  neither is idle to answer. The higher id stops waiting after psi and helps the lower (D29);
  under Parker's suppression both would wait until lambda, give up together, and start again.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 3, search: [1, 2]}
  - {id: b1, weight: 3, distance: 3, search: [1, 2]}
simulation:
  ticks: 300
