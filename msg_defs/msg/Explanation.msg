# A tradeoff-focused contrastive explanation of a navigation plan.

std_msgs/Header header
uint32 plan_id           # id of the plan this explains (matches PlannerStatus.plan_id)
string criterion         # total | average
string start             # start location
string goal              # goal location
Plan solution            # the robot's plan
Alternative[] alternatives
string[] already_best    # QAs whose solution value is already the best possible
SkippedQA[] skipped      # QAs not explored, with reasons
string style             # verbalisation style used for `text`
string text              # the explanation in words
