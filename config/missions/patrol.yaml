# A security round repeated forever: copy room, lab, open desks, back to the first hallway
# junction. Planned under the long-run average cost criterion; explained per patrol round.
mission: patrol
map: ../maps/default_floor.yaml
waypoints: [h2, copy_room, lab, open_desks]
max_steps_per_round: 20    # every round is padded to 20 steps with zero-cost waits at h2
profile:
  prices:
    travel_time: {cost: 1, per: 1}
    collision: {cost: 10, per: 0.1}
    intrusiveness: {cost: 11, per: 1}
