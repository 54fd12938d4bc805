name: late-searcher-at-the-wall
description: >
  Test fixture (spec/world.md section 2; spec/model.md step 4): r0 and r1 both search for the
  light box; r0 finds it first and pushes it to the wall while r1 still searches, and the done
  may reach r1 a tick late. r1 may then end its search at a box already at the wall: it moves
  no further (distance never below 0), and r1's task is over. Box b1, of lower priority, keeps
  the mission going past b0.
robots:
  - {id: r0, strength: 2}
  - {id: r1, strength: 2}
boxes:
  - {id: b0, weight: 1, distance: 1, search: [1, 3], priority: 1}
  - {id: b1, weight: 1, distance: 2, search: [4, 4]}
channel:
  delay: [0, 1]
