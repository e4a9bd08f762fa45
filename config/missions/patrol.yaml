# A security round repeated forever: copy room, lab, open desks, back to the hallway at h2.
# Planned under the long-run average cost criterion; explained per patrol round.
mission: patrol
map: ../maps/default_floor.yaml
waypoints: [h2, copy_room, lab, open_desks]
# Every round is padded to this many steps (moves, then zero-cost waits at h2); the default
# is the fewest moves of a round plus 4.
max_steps_per_round: 14
profile:
  prices:
    travel_time: {cost: 1, per: 1}
    collision: {cost: 10, per: 0.1}
    intrusiveness: {cost: 11, per: 1}
