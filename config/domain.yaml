# Constants of the navigation model; the values are the original implementation's.
speeds: [0.35, 0.7]          # m/s; setSpeed switches between them
start_speed: 0.35            # the robot starts at half speed
collision_above: 0.35        # collisions happen only at speeds above this
collision_probability:       # expected collisions per moveTo at speed > collision_above
  clear: 0.0
  sparse: 0.2                # the original's PARTIALLY_OCCLUDED
  dense: 0.4                 # the original's OCCLUDED
intrusiveness:               # per arrival at a location of this area kind
  public: {level: non-intrusive, penalty: 0}
  semi-private: {level: somewhat-intrusive, penalty: 1}
  private: {level: very-intrusive, penalty: 3}
step_offset: 0.0001          # cost of every action (moveTo and setSpeed): breaks ties towards shorter plans
max_step:                    # the original's max-step-value (hi) when a profile gives prices;
  collision: 1.0             # travel time's is the longest corridor / the slowest speed
  intrusiveness: 3.0
bump:                        # stochastic variant (off): with this probability a moveTo on a corridor
  probability: 0.0           # of this density is bumped and costs this many more seconds
  seconds: 0.0
  density: dense
