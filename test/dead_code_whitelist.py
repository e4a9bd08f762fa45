"""Names the dead-code check (test_dead_code.py) must not report: each is used by a library that
reads it by name, which no static scan of this repository sees. Keep this list short; a name
here says who uses it."""

# highspy.HighsLp fields, read by HiGHS when the model is passed (core/lp.py)
_.num_row_, _.col_cost_, _.col_lower_, _.col_upper_, _.row_lower_, _.row_upper_  # noqa
_.format_, _.start_, _.index_, _.value_, _.integrality_  # noqa
# matplotlib's legend handler protocol (navigation/pictures.py)
_.legend_artist  # noqa
fontsize  # noqa
# ROS message fields, sent on the wire (ros/messages.py)
_.map_load_time  # noqa
# rclpy.lifecycle's transition callbacks, called by name (ros/lifecycle.py)
_.on_configure, _.on_cleanup, _.on_shutdown  # noqa
# the report reader dispatches on a topic's name: getattr(self, "_on_" + topic) (ros/recording/report_read.py)
_._on_explainable_nav_context, _._on_explainable_nav_explanation, _._on_explainable_nav_answers  # noqa
_._on_explainable_nav_change_explanation, _._on_explainable_nav_plan_change, _._on_planner_requests  # noqa
_._on_planner_parameter_changes, _._on_explainable_nav_status, _._on_explainable_nav_preference_requests  # noqa
_._on_explainable_nav_preference_answers, _._on_explainable_nav_prefer_requests  # noqa
_._on_explainable_nav_prefer_answers  # noqa
