# Parameters of the explainer node (explainable_nav.ros.explainer_node), every one with its default.
#   ros2 run explainable_nav explainer --ros-args --params-file config/explainer.yaml
# /**/ matches the node in any namespace (a robot's, e.g. /robot1/explainer, or none).
/**/explainer:
  ros__parameters:
    style: paper                 # paper | xplanning
    planner: planner             # the node whose ~/why_not and ~/check_preference solve queries
                                 # (relative: the planner in the explainer's namespace)
    service_timeout: 60.0        # seconds to wait for the planner's answer
    path_resolution: 0.05        # metres between the poses of explainable_nav/path (as Nav2's planners)
    autostart: true              # configure and activate at start-up; false: wait for a lifecycle manager
    markers:
      line_width: 0.15           # metres, a full-speed leg; slower legs are thinner
      location_size: 0.3         # metres, a location's area-kind shape
    record: false
    record_dir: explainable_nav_logs   # one explainer_<UTC time>.mcap per run
