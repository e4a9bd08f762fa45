# Carrying something fragile: collisions are what the user minds most.
mission: goal
map: ../maps/default_floor.yaml
start: lobby
goal: east_stairs
profile:
  prices:
    collision: {cost: 40, per: 0.1}
    travel_time: {cost: 1, per: 1}
    intrusiveness: {cost: 5, per: 1}
