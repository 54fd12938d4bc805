name: late-lower-requester
description: >
  Test fixture (D26, spec/model.md 3b offer): r1 is fast and r0 slow on the heavy box, so r1
  may ask for help first and r2 accept it; r0's request can then reach r1 before or with r2's
  acceptance. A requester that hears a lower id's request for its own box takes no partner.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2, speed: 4}
  - {id: r2, strength: 2}
boxes:
  - {id: b0, weight: 3, distance: 2, search: [1, 8]}
