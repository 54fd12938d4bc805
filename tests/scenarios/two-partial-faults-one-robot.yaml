name: two-partial-faults-one-robot
description: >
  Test fixture (spec/world.md section 5, D23): r0 loses strength twice, first to 1, then to
  a value above that, 2. A fault never raises strength: after both, r0 has strength 1.
robots:
  - {id: r0, strength: 3}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 4, search: [1, 1]}
faults:
  - {robot: r0, kind: partial, strength: 1, at: 2}
  - {robot: r0, kind: partial, strength: 2, window: [3, 4]}
simulation:
  ticks: 60
