# A Prefer request as the explainer received it (published and recorded on
# explainable_nav/prefer_requests; a topic type, so rosbags and replay can read it).

std_msgs/Header header   # stamp: when the request arrived
uint32 query_id          # pairs the request with its PreferAnswer
uint32 plan_id
uint32 alternative
string[] route
bool apply
bool earlier
