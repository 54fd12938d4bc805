name: lossy-delayed-channel
description: >
  Test fixture (spec/model.md section 4; spec/conformance.md section 2): a copy may wait a
  tick and one may be lost, so a tick has copies that may be held and lost, copies past their
  delay that must be delivered or lost, and, once the loss is spent, copies that can only be
  delivered. The oracle's pruning of the environment's choices (may_deliver, lose_late) is
  checked on every reachable state.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 1, search: [1, 1]}
channel:
  delay: [0, 1]
  loss_budget: 1
simulation:
  ticks: 60
