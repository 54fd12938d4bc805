name: crash-over-delayed-channel
description: >
  Test fixture (spec/world.md section 4, "Crashed receivers"; D23): every copy is delayed
  1 tick, so copies to r1 are in flight whenever it crashes. They vanish at the crash; none is
  held for a crashed robot, delivered to it or lost (spending the loss budget). Two copies may be
  lost in one tick: each costs one of the budget.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 2, search: [1, 2]}
channel:
  delay: [1, 1]
  loss_budget: 2
faults:
  - {robot: r1, kind: crash, window: [1, 6]}
simulation:
  ticks: 60
