# A QA for which no alternative is given, and why.

string qa        # QA name
string reason    # machine-readable reason, e.g. already_best, already_improved, infeasible, time_limit
string detail    # human-readable detail
float64 threshold # infeasible: the θ no plan could meet, in the units of the values; 0 otherwise
