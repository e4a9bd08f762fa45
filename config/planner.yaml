# Parameters of the planner node (explainable_nav.ros.planner_node), every one with its default.
#   ros2 run explainable_nav planner --ros-args --params-file config/planner.yaml
#   explainable-nav bringup --params-file config/planner.yaml --params-file config/explainer.yaml
# `ros2 param describe /planner <name>` (or the node's source) gives each one's description.
# /**/ matches the node in any namespace (a robot's, e.g. /robot1/planner, or none).
/**/planner:
  ros__parameters:
    # Map source: a map file (our YAML, the original's JSON, a map_server map YAML or our roadmap
    # file naming one with its masks; grids are built with roadmap.*), or empty to build a roadmap
    # from the occupancy grid on map_topic and the two Nav2-style semantic masks.
    map_file: ""
    map_topic: map                         # relative (Nav2's manner): a namespace moves every topic
    area_mask_topic: explainable_nav/area_mask         # cell values: roadmap.area_values
    density_mask_topic: explainable_nav/density_mask   # cell values: roadmap.density_values
    goal_topic: goal_pose                  # RViz "2D Goal Pose"
    initialpose_topic: initialpose         # RViz "2D Pose Estimate"
    pose_topic: amcl_pose                  # the robot's localisation; each new goal starts at its latest pose
    pose_type: PoseWithCovarianceStamped   # or Odometry (nav_msgs) for an odometry topic; pose_topic "" = none
    frame_id: map
    start: ""                              # a location id or "x,y"; empty: the latest pose or initialpose
    patrol: []                             # e.g. [h2, copy_room, lab]: patrol them in order forever (long-run
                                           # average cost, explained per round); [] = goals from goal_topic
    mask_wait: 0.0                         # seconds the first roadmap waits for a mask not yet received (the
                                           # status names it); 0 = build on the map, again per mask
    snap_tolerance: 1.5                    # metres from a pose to its nearest location
    off_route_tolerance: 0.25              # metres: a followed pose this close to a location the announced
                                           # goal route never passes re-plans the goal from there, once per
                                           # excursion (capped by snap_tolerance); 0 = never
    path_resolution: 0.05                  # metres between the poses of the action's path (as Nav2's planners)
    autostart: true                        # configure and activate at start-up; false: wait for a lifecycle manager
    roadmap:
      spacing: 1.0                         # metres between roadmap locations
      occupied_threshold: 65               # map cells >= this are obstacles (-1 unknown: too)
      diagonal: true
      knight: true                         # also (1, 2) lattice steps: 16 directions, straighter routes
      refine: 4                            # near obstacles a lattice 4 times finer: narrow passages kept
      robot_radius: 0.0                    # metres: the disc swept along a corridor stays on free cells
      inflation: 0.0                       # metres of margin beyond robot_radius (Nav2's inflation layer)
      memory_budget_mb: 2048                 # MiB for a roadmap + MDP; a finer lattice is refused first
      area_kinds: [public, semi-private, private]
      area_values: [0, 50, 100]            # mask value of each kind; -1 = no information = public
      density_kinds: [clear, sparse, dense]
      density_values: [0, 50, 100]         # -1 = no information = clear
    regions_file: ""                       # named regions (docs/regions.md): lattice routes told by them
    domain_file: ""                        # empty: the embedded config/domain.yaml
    profile_file: ""                       # empty: the embedded default mission's profile
    profile_dirs: []                       # folders (besides config/profiles) a CheckPreference request
                                           # may name a profile_file in; read-only
    prefer_apply: true                     # false: Prefer never sets cost.* (read-only; docs/ros.md, Permissions)
    profile_max_bytes: 1048576             # largest profile file a CheckPreference request may name
    cost:                                  # dollars per unit; setting one at run time re-plans;
                                           # these override profile_file's prices (delete them to use its)
      travel_time: 1.0                     # per second
      collision: 100.0                     # per expected collision
      intrusiveness: 11.0                  # per intrusiveness-penalty point
    alternatives:
      order: "travel_time,collision,intrusiveness"   # exploration order; "" = the profile's
      time_limit: 30.0                     # seconds per alternative's constrained solve
    record: false
    record_dir: explainable_nav_logs       # one planner_<UTC time>.mcap per run
