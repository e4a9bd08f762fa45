# One quality attribute's vocabulary, as the explanation words need it (no weight: the words do
# not depend on it). An empty string is "not given".

string name
string kind                   # count | standard | nonstandard (QAValue.KIND_*)
string unit                   # standard: the unit, e.g. "second"
string unit_plural
string noun                   # what it is called in a sentence, e.g. "travel time"
string event                  # count: the counted event, e.g. "collision"
string[] level_names          # nonstandard: the levels, e.g. ["none", "somewhat", "very"]
float64[] level_penalties     # the penalty of each level (same order)
float64 scale
bool has_improvement          # the next two are the alternatives' improvement rule for this QA
float64 improvement_relative  # an alternative improves the solution's value by at least this fraction
float64 improvement_absolute  # ... plus this amount (in the QA's unit)
