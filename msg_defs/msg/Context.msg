# The problem context the explainer needs besides the typed plan: the QA vocabulary, the
# alternatives' improvement rule and the roadmap. Planner -> explainer, latched; it changes only
# with the map or the settings, not per goal.

std_msgs/Header header     # frame_id: the frame of the locations' x, y
uint32 plan_id             # the first plan it applies to
float64 fastest            # top speed (m/s), which route texts mark with "=>"; NaN: not given
bool lattice               # the map is a roadmap built from a grid (routes told by straight runs)
string per                 # unit of the plans' long-run averages ("patrol round"); empty: goal missions
float64 tolerance          # values closer than this are equal
float64 time_limit         # seconds per alternative; NaN: not given
QADefinition[] qas
Location[] locations
Corridor[] corridors
string[] location_regions  # the named region of each location (same order; "" none); empty: no regions layer
