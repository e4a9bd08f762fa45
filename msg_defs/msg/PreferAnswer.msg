# The answer to a Prefer request, refusals too (explainable_nav/prefer_answers): the fields of
# srv/Prefer's response.

std_msgs/Header header   # stamp: when the answer went out
uint32 query_id          # the PreferQuery it answers
bool success
string message           # the reason when success is false; what was done when true
string status            # changed | unchanged | impossible
string[] qa_names
float64[] prices
float64[] previous_prices
float64 distance
bool applied
uint32[] changed_plans
string text
bool dominated
string[] strengths
string[] rivals
float64[] rival_values
string nearest
float64[] nearest_values
float64[] nearest_prices
