# A user profile for check-preference: every second costs $4.
prices:
  travel_time: {cost: 4, per: 1}
  collision: {cost: 10, per: 0.1}
  intrusiveness: {cost: 11, per: 1}
