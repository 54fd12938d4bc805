name: two-robots-one-heavy
description: >
  The smallest team that needs help: two equal robots and one box neither can push alone.
  Both pick the box, both find it heavy, and the higher id helps the lower one (D29).
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 4, search: [1, 2]}
simulation:
  ticks: 200
