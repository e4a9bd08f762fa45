# A CheckPreference request as the explainer received it (published and recorded on
# explainable_nav/preference_requests; a topic type, so rosbags and replay can read it).

std_msgs/Header header   # stamp: when the request arrived
uint32 query_id          # pairs the request with its PreferenceAnswer
string[] qa_names
float64[] weights
string profile_file
