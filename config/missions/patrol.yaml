# A security round repeated forever: from the main hallway down to the lab and back.
# Planned under the long-run average cost criterion; explained per patrol round.
mission: patrol
map: ../maps/default_floor.yaml
waypoints: [h4, lab]
# Every round is padded to this many steps (moves, then zero-cost waits at h4); default:
# the fewest moves of a round plus 4.
max_steps_per_round: 8
profile:
  prices:
    travel_time: {cost: 1, per: 1}
    collision: {cost: 10, per: 0.1}
    intrusiveness: {cost: 11, per: 1}
