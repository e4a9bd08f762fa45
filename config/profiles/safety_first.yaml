# A user profile for check-preference: collisions cost five times the study's price.
prices:
  travel_time: {cost: 1, per: 1}
  collision: {cost: 50, per: 0.1}
  intrusiveness: {cost: 11, per: 1}
