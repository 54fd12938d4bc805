name: three-robots-priority-crash
description: >
  Priority-based suppression at work (motivation.md 3.3, D6): r1 may crash at any time. When
  the helper chosen for the high-priority heavy box b1 crashes, r2, pushing the low-priority
  light box b0, leaves it to help with b1. Parker's suppression would keep r2 on b0.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
  - {id: r2, strength: 2}
boxes:
  - {id: b0, weight: 2, distance: 6, search: [1, 1], priority: 0}
  - {id: b1, weight: 3, distance: 4, search: [1, 1], priority: 1}
faults:
  - {robot: r1, kind: crash, window: [1, null]}
simulation:
  ticks: 300
