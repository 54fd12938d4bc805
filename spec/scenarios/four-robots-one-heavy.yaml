name: four-robots-one-heavy
description: >
  Four robots, one heavy box: all four find it heavy and all four ask for help. Only the
  lowest id is helped (D26); with a long psi a second requester must not form a second pair on
  the same box while it waits to yield.
params: {psi: 6}
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2}
  - {id: r3, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 3, search: [1, 2]}
simulation:
  ticks: 300
