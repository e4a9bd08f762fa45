# A delivery in a hurry: time is expensive, bumping into things and intruding are cheap.
mission: goal
map: ../maps/default_floor.yaml
start: elevator
goal: lab
profile:
  prices:
    travel_time: {cost: 3, per: 1}
    collision: {cost: 5, per: 0.1}
    intrusiveness: {cost: 2, per: 1}
