# The speed of each leg of a dense path (nav_msgs/Path on the same plan): leg i is driven from
# path.poses[start_index[i]] to path.poses[end_index[i]] at speed[i] m/s, between the roadmap
# locations from_location[i] -> to_location[i]. A controller sets its speed limit per leg.

std_msgs/Header header
uint32 plan_id
uint32[] start_index
uint32[] end_index
float64[] speed
string[] from_location
string[] to_location
