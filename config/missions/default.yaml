# The default mission: carry the mail from the east stairs to the copy room.
# Prices like the original study's: dollars per unit of each QA. The listing order is the
# order in which alternatives are explored.
mission: goal
map: ../maps/default_floor.yaml
start: east_stairs
goal: copy_room
profile:
  prices:
    travel_time: {cost: 1, per: 1}       # $1 per second of travel time
    collision: {cost: 10, per: 0.1}      # $10 per 0.1 expected collision
    intrusiveness: {cost: 11, per: 1}    # $11 per intrusiveness-penalty point
