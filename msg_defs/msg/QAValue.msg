# One quality attribute (QA) of a plan, with the vocabulary an explanation needs.

string KIND_COUNT=count
string KIND_STANDARD=standard
string KIND_NONSTANDARD=nonstandard

string name            # QA name, e.g. "time"
string kind            # count | standard | nonstandard
string noun            # what is counted or measured, e.g. "collision"
string unit            # unit of a standard measurement, e.g. "second" (empty otherwise)
float64 value          # expected value of the QA under the plan
string[] event_levels  # nonstandard QA: the level names, e.g. ["none", "some", "very"]
float64[] event_values # expected count of each level (same order as event_levels)
