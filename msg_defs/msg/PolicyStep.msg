# One step of a deterministic policy: in `state` take `action`.

string ACTION_MOVE_TO=moveTo
string ACTION_SET_SPEED=setSpeed

string state                  # state identifier
string action                 # action identifier
string location               # the robot's location in this state
float64 speed                 # the robot's speed setting in this state (m/s)
string action_type            # moveTo | setSpeed
string target                 # moveTo: the destination location (empty otherwise)
float64 target_speed          # setSpeed: the new speed (m/s)
geometry_msgs/Point position  # position of `location` in the map frame
