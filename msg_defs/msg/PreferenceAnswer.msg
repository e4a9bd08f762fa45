# The answer to a CheckPreference request, refusals too (explainable_nav/preference_answers).

std_msgs/Header header   # stamp: when the answer went out
uint32 query_id          # the PreferenceQuery it answers
bool success
string message           # the reason when success is false
bool aligned
float64 score
Plan best
Plan robot
float64 gain
