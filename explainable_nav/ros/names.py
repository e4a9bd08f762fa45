"""Topic and service names of both nodes, relative in the Nav2 manner.

A relative name resolves in the node's namespace, so ``--ros-args -r __ns:=/robot1`` moves
every topic and service of a robot (``/robot1/map``, ``/robot1/goal_pose``,
``/robot1/explainable_nav/plan``, ...) and ``-r goal_pose:=/my_goal`` remaps any one of them.
``~/`` names belong to the node (``/robot1/planner/why_not``). Without a namespace they
resolve to the absolute names that :func:`absolute` gives (what a recording holds).

>>> absolute(PLAN), absolute(MAP), absolute(WHY_NOT, node="planner")
('/explainable_nav/plan', '/map', '/planner/why_not')
"""

from __future__ import annotations

# --- the robot stack's (Nav2, map_server, RViz, AMCL) -------------------------------------
MAP = "map"  # nav_msgs/OccupancyGrid, map_server
GOAL = "goal_pose"  # geometry_msgs/PoseStamped, RViz "2D Goal Pose"
INITIALPOSE = "initialpose"  # geometry_msgs/PoseWithCovarianceStamped, RViz "2D Pose Estimate"
POSE = "amcl_pose"  # geometry_msgs/PoseWithCovarianceStamped, Nav2 AMCL (or a nav_msgs/Odometry topic)

# --- ours -----------------------------------------------------------------------------------
AREA_MASK = "explainable_nav/area_mask"  # nav_msgs/OccupancyGrid, Nav2-style mask of area kinds
DENSITY_MASK = "explainable_nav/density_mask"  # nav_msgs/OccupancyGrid, mask of obstacle density
PLAN = "explainable_nav/plan"  # explainable_nav_msgs/Explanation without text: planner -> explainer
PLAN_CHANGE = "explainable_nav/plan_change"  # explainable_nav_msgs/PlanChange without text: planner -> explainer
CHANGE_EXPLANATION = "explainable_nav/change_explanation"  # explainable_nav_msgs/PlanChange with its words
CONTEXT = "explainable_nav/context"  # explainable_nav_msgs/Context: QA vocabulary + roadmap
STATUS = "explainable_nav/status"  # explainable_nav_msgs/PlannerStatus
EXPLANATION = "explainable_nav/explanation"  # explainable_nav_msgs/Explanation
TEXT = "explainable_nav/explanation_text"  # std_msgs/String
PATH = "explainable_nav/path"  # nav_msgs/Path: dense (a pose every path_resolution m), facing along the route
PATH_SPEEDS = "explainable_nav/path_speeds"  # explainable_nav_msgs/LegSpeeds: the speed of each leg of PATH
MARKERS = "explainable_nav/markers"  # visualization_msgs/MarkerArray
ANSWERS = "explainable_nav/answers"  # explainable_nav_msgs/Explanation: Explain service answers
PREFERENCE_REQUESTS = "explainable_nav/preference_requests"  # explainable_nav_msgs/PreferenceQuery
PREFERENCE_ANSWERS = "explainable_nav/preference_answers"  # explainable_nav_msgs/PreferenceAnswer
EXPLAIN_SERVICE = "explainable_nav/explain"  # explainable_nav_msgs/srv/Explain, the explainer's
CHECK_PREFERENCE_SERVICE = "explainable_nav/check_preference"  # explainable_nav_msgs/srv/CheckPreference
PREFER_SERVICE = "explainable_nav/prefer"  # explainable_nav_msgs/srv/Prefer, the explainer's
PREFER_REQUESTS = "explainable_nav/prefer_requests"  # explainable_nav_msgs/PreferQuery: Prefer requests as received
PREFER_ANSWERS = "explainable_nav/prefer_answers"  # explainable_nav_msgs/PreferAnswer: each Prefer answer

# --- the planner node's own (recorded only, or its services for the explainer) ----------------
PARAMETERS = "~/parameter_changes"  # std_msgs/String JSON: all at start-up, then each change (recorded)
REQUESTS = "~/requests"  # std_msgs/String JSON: each goal / re-plan the planner took on (recorded)
WHY_NOT = "~/why_not"  # explainable_nav_msgs/srv/Explain
PLANNER_CHECK_PREFERENCE = "~/check_preference"  # explainable_nav_msgs/srv/CheckPreference
PLANNER_PREFER = "~/prefer"  # explainable_nav_msgs/srv/Prefer
#: The planner's action (explainable_nav_msgs/action/ComputeExplainedPath), in the namespace as
#: Nav2's compute_path_to_pose is: a behaviour tree or nav2_simple_commander calls it by this name.
COMPUTE_EXPLAINED_PATH = "compute_explained_path"

#: The explainer's default ``planner`` parameter: relative, so it is the planner of its own namespace.
PLANNER_NODE = "planner"


def absolute(name: str, namespace: str = "/", node: str = PLANNER_NODE) -> str:
    """``name`` resolved in ``namespace`` (``~`` = ``node``'s), as rcl resolves it."""
    ns = "/" + namespace.strip("/")
    if name.startswith("/"):
        return name
    if name.startswith("~"):
        name = f"{node}{name[1:]}"
    return f"{ns.rstrip('/')}/{name}"
