# During office hours: keep out of offices and meeting rooms.
mission: goal
map: ../maps/default_floor.yaml
start: reception
goal: meeting_b
profile:
  prices:
    intrusiveness: {cost: 40, per: 1}
    travel_time: {cost: 1, per: 1}
    collision: {cost: 10, per: 0.1}
