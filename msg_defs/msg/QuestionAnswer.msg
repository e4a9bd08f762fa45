# The answer to an Ask request, refusals too (explainable_nav/question_answers): the question as
# asked and every field of srv/Ask's response, so a recording holds both.

# why not via X / avoiding Y / along this route?; why can't you get there?; what are my options?
string KIND_WHY_NOT=why_not
string KIND_WHY_UNREACHABLE=why_unreachable
string KIND_OPTIONS=options

std_msgs/Header header  # stamp: when the answer went out
uint32 query_id         # one per request, in arrival order
string kind             # why_not | why_unreachable | options
string[] via            # the question (why_not)
string[] avoid
string[] route          # the route asked; a drawn path: the roadmap locations it was matched to
string goal             # why_unreachable: the goal location asked about
bool success
string message          # the reason when success is false; a one-line summary when true
uint32 plan_id          # the robot's plan the answer is about (0 = none)
string status           # why_not: answered | already | impossible; why_unreachable: blocked | reachable | apart;
                        # options: front
string reason           # impossible: which part of the question makes it so
string text             # what the robot says
Plan plan               # the robot's plan (why_not, options)
Plan asked              # why_not: the cheapest plan that does what was asked;
                        # why_unreachable: the optimal plan once the blocking elements are open
string[] qa_names       # order of the arrays below and of every OptionPoint's values
float64[] gains         # why_not: by how much `asked` is better on each QA (0 = not better)
float64[] losses        # why_not: by how much it is worse on each QA (0 = not worse)
float64 extra_cost      # why_not: what `asked` costs more under the robot's prices
string[] blocking       # why_unreachable: the fewest map elements in the way, by name
string[] blocking_kinds # location | corridor | cell, one per blocking
bool exact              # why_unreachable: the blocking elements are proven the fewest
string[] axes           # options: the two QAs the user named
OptionPoint[] points    # options: the front, in lexicographic order of the QA values
