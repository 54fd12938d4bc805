name: three-robots-one-heavy-lossy
description: >
  The same mission over a channel that delays each copy up to 1 tick and loses up to 1.
  The paper's box pushing in small: three robots, two light boxes and one heavy box. The robot
  that finds the heavy box asks for help; a robot that has finished its light box answers.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 3, search: [1, 2]}
  - {id: b1, weight: 2, distance: 4, search: [1, 2]}
  - {id: b2, weight: 3, distance: 4, search: [1, 2]}
channel:
  delay: [0, 1]
  loss_budget: 1
simulation:
  ticks: 400
  loss_probability: 0.2
