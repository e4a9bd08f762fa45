# Why the planner changed its plan: the previously announced plan carried over to the changed
# model and evaluated there exactly, against the new plan. Values are in the units the
# explanation states (totals; a patrol's per round).

string REASON_MAP=map          # a new floor map
string REASON_MASK=mask        # a new area or density mask
string REASON_POSE=pose        # the robot is somewhere else
string REASON_PRICES=prices    # prices or other planner parameters

std_msgs/Header header
uint32 previous_plan_id        # the announced plan (Explanation.plan_id)
uint32 new_plan_id             # the new plan (Explanation.plan_id)
string reason                  # map | mask | pose | prices
string criterion               # total | average
string per                     # unit of a long-run average ("patrol round"); empty for totals
ChangedElement[] changes       # on the old route, in travel order; then prices and start
uint32 changes_elsewhere       # map changes off the old route (not told)
string old_route               # the announced route, e.g. "h2 => h3 => h4"
string new_route
QAValue[] old_before           # the announced plan's values in the old model
bool old_executable            # false: the old plan cannot be followed in the new model
string not_executable          # why not (empty when executable)
QAValue[] old_after            # the old plan's values in the new model (empty when not executable)
QAValue[] new_values           # the new plan's values
bool same_plan                 # the new plan is the old one: nothing to explain
bool off_route                 # the new route starts at a location the old route does not pass
geometry_msgs/Point[] old_route_points   # the old route as a polyline (for markers)
geometry_msgs/Point[] new_route_points
geometry_msgs/Point[] changed_segments   # pairs of points: the corridors that changed on the old route
string style                   # verbalisation style of `text` (set by the explainer)
string text                    # the explanation in words (set by the explainer)
