# One point of the exact Pareto front of routes ("what are my options?").

float64[] values        # stated value of each QA (per round for a patrol), in the answer's qa_names order
float64 cost            # its cost under the robot's prices
string route            # the route in words
string[] adds           # locations it passes that the robot's plan does not
string[] drops          # locations the robot's plan passes that it does not
bool is_plan            # the robot's plan (same values)
bool is_alternative     # one of the plan's paper alternatives (same values)
