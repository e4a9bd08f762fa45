# Planner state, published on every change and periodically while solving.

uint8 IDLE=0
uint8 SOLVING=1
uint8 DONE=2
uint8 ERROR=3

std_msgs/Header header
uint8 state        # IDLE | SOLVING | DONE | ERROR
float32 progress   # 0..1 while SOLVING
uint32 plan_id     # id of the plan being solved / last solved
string message     # reason on ERROR, otherwise a short description
