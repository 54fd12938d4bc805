name: weak-pair
description: >
  spec/properties.md 6.1, a pair too weak for its box never lets go: r1 + r2 could move b0,
  but r0, the lowest id, ends up requester and r1 its partner, and r0 + r1 = 3 < 4 never
  moves it; at lambda they give up and form the same pair again (docs/findings.md).
robots:
  - {id: r0, strength: 1}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2}
boxes:
  - {id: b0, weight: 4, distance: 3, search: [1, 1]}
simulation:
  ticks: 400
