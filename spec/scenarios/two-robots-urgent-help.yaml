name: two-robots-urgent-help
description: >
  Help must be quick: with theta 12 a requester that waits longer than lambda = 8 ticks gives
  up. The (1 + Help_Request) boost lets the helper's motivation cross theta in time; without
  it (the mutant no-help-boost) the requester gives up first, every time, and the box never
  moves.
params: {theta: 12, lambda: 8, psi: 8}
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 2}
simulation:
  ticks: 200
