name: two-robots-one-heavy-crash
description: >
  r1 may crash at any tick up to 12. Without it the heavy box cannot move: r0 must not wait
  for help forever but give up after lambda and try again (no-stuck-behaviour). The mission
  properties judge the runs without the crash, where the team can still move b0.
params: {lambda: 20}
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 3}
faults:
  - {robot: r1, kind: crash, window: [1, 12]}
simulation:
  ticks: 200
