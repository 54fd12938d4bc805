name: four-robots-two-heavy
description: >
  Two heavy boxes for four robots: two pairs must form, and a third robot must never join one.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2, speed: 2}
  - {id: r3, strength: 3}
boxes:
  - {id: b0, weight: 4, distance: 4, search: [1, 3]}
  - {id: b1, weight: 4, distance: 3, search: [1, 2]}
simulation:
  ticks: 300
