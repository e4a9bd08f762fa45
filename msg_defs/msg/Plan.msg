# A deterministic policy with its exactly evaluated QA values.

PolicyStep[] policy  # the steps reachable from the start, in visiting order
QAValue[] qa         # expected value of every QA (the file's / mission's QA order)
float64 cost         # scalarised cost under the user's (original) weights
