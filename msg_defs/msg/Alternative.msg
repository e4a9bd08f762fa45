# A Pareto-optimal alternative plan that improves one QA over the solution.

Plan plan
string improves       # name of the QA this alternative improves
QAValue[] gains       # QAs that are better than in the solution (value = improvement amount)
QAValue[] losses      # QAs that are worse than in the solution (value = deterioration amount)
bool proven_optimal   # false when the solver stopped (e.g. time limit) before proving optimality
float64 gap           # how far its objective may be above the best possible, relative: 0 when proven optimal, inf when no bound was proven
float64 threshold     # θ: the bound on E[improves] it was asked to meet, in the units of the values
