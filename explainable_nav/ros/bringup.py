"""Both nodes in one process, for a robot: ``explainable-nav bringup``.

One shared MCAP recorder (one file per run) when recording is asked for on the command line;
otherwise each node follows its own ``record`` parameter.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import rclpy
from rclpy.parameter import Parameter

from explainable_nav.errors import ExplainableNavError, InputError
from explainable_nav.ros.common import Recording, spin


def make_nodes(recording: Recording | None = None, planner_overrides: Sequence = (),
               explainer_overrides: Sequence = ()) -> list:
    """A planner and an explainer; with a shared ``recording`` the explainer does not record the
    planner's outputs a second time."""
    from explainable_nav.ros.explainer_node import ExplainerNode
    from explainable_nav.ros.planner_node import PlannerNode

    planner = PlannerNode(recording, parameter_overrides=list(planner_overrides))
    explainer = ExplainerNode(recording, record_inputs=recording is None,
                              parameter_overrides=list(explainer_overrides))
    return [planner, explainer]


def run(ros_args: Sequence[str] = (), record_dir: str | None = None,
        planner_parameters: Mapping[str, Any] | None = None) -> int:
    """Init, start both nodes, spin until Ctrl-C, close the recording, shut down.
    ``planner_parameters`` override the planner's (over parameter files and ``--ros-args``)."""
    # The node modules (numpy, scipy, the engine: ~2 s) load before the recording file exists,
    # so a Ctrl-C once it does finds the nodes up and stops them cleanly.
    import explainable_nav.ros.explainer_node  # noqa: F401
    import explainable_nav.ros.planner_node  # noqa: F401

    rclpy.init(args=["explainable-nav", "--ros-args", *ros_args] if ros_args else None)
    recording = Recording.open(True, record_dir, "bringup") if record_dir else None
    try:
        nodes = make_nodes(recording, [Parameter(n, value=v) for n, v in (planner_parameters or {}).items()])
    except BaseException as exc:
        if recording:
            recording.close()
        if rclpy.ok():
            rclpy.shutdown()
        if isinstance(exc, KeyboardInterrupt):
            return 0  # Ctrl-C while starting: as clean a stop as after it
        if isinstance(exc, ExplainableNavError) or not isinstance(exc, Exception):
            raise
        raise InputError(f"{type(exc).__name__}: {exc}") from None  # the CLI prints one line, exit 2
    if recording:
        nodes[0].get_logger().info(f"recording both nodes to {recording.path}")

    def close() -> None:
        for n in nodes:
            n.close()
        if recording:
            recording.close()

    spin(nodes, on_exit=close)
    return 0
