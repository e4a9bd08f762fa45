"""Shared pytest fixtures.

Tests marked `slow` (many seconds each) are collected first; see `pytest_collection_modifyitems`.

ROS isolation (used by every test that touches rclpy or DDS):
`pytest_configure` sets, before any test module is imported and in every xdist worker,
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  (no traffic leaves this machine),
  ROS_DOMAIN_ID=<an id no other pytest run on this machine holds>  (claimed with a lock file,
      so two runs or two xdist workers never see each other's nodes),
  ROS_LOG_DIR=<a temp dir>  (no logs in ~/.ros),
  AMENT_PREFIX_PATH=sys.prefix when unset  (the pip-installed ROS wheels keep their ament index there).
Subprocesses inherit this environment; the `ros_env` fixture returns a copy of it for `subprocess`,
and `rclpy_context` gives an initialised rclpy Context that is shut down after the test.

`make_explanation(text)` builds a fully populated explainable_nav_msgs/Explanation (every nested
type, arrays, non-default numbers) for wire, recording and replay tests.
"""

from __future__ import annotations

import fcntl
import os
import sys
import tempfile
from pathlib import Path
from typing import IO, Iterator

import pytest

# Linux DDS port arithmetic allows domain ids 0..101; 0 is the default that live robots use.
_DOMAIN_IDS = range(1, 102)
_domain_lock: IO[str] | None = None


def _claim_domain_id() -> int:
    """Hold an flock on a per-id file for the life of this process; return the claimed id."""
    global _domain_lock
    lock_dir = Path(tempfile.gettempdir()) / "explainable_nav_test_domains"
    lock_dir.mkdir(exist_ok=True)
    start = os.getpid() % len(_DOMAIN_IDS)
    for i in range(len(_DOMAIN_IDS)):
        domain = _DOMAIN_IDS[(start + i) % len(_DOMAIN_IDS)]
        handle = open(lock_dir / f"{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _domain_lock = handle
        return domain
    raise RuntimeError(f"all ROS domain ids are held by other test runs (locks in {lock_dir})")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: a case of many seconds; run first, and left out by -m 'not slow'")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    os.environ["ROS_DOMAIN_ID"] = str(_claim_domain_id())
    os.environ["ROS_LOG_DIR"] = tempfile.mkdtemp(prefix="explainable_nav_roslog_")
    if not os.environ.get("AMENT_PREFIX_PATH"):
        os.environ["AMENT_PREFIX_PATH"] = sys.prefix


#: The cases that took over ~20 s in a full `pytest -n 2 test` (one run, 2 cores at load 12-31;
#: most take a third of that on a quiet machine), by node id or its prefix. Marked here, in one
#: list, rather than in each file: re-measure with `--durations=40` and keep it short.
SLOW = (
    "test/test_engine_lagrange.py::test_branching_bound_is_at_least_the_sweeps_and_below_the_deterministic_optimum",
    "test/test_engine_lagrange.py::test_auto_with_the_lagrangian_branching_is_exact_or_says_its_gap",
    "test/test_engine_lagrange.py::test_sweep_policy_meets_theta_and_bound_is_below_the_deterministic_optimum",
    "test/test_nav_conformance.py::test_check_preference_reproduces_answer_key_and_score_card_by_solving[question-mission33]",
    "test/test_ros_recording_crash.py::test_bringup_on_a_full_disk_keeps_planning_and_reports_the_error_once",
    "test/test_input_properties.py::test_malformed_mdp_files_get_one_line",
    "test/test_input_properties.py::test_malformed_maps_get_one_line",
    "test/test_engine_inverse.py::test_inferred_weights_make_the_chosen_policy_optimal_and_are_the_closest",
    "test/test_engine_solvers.py::test_a_clipped_big_m_is_reported_as_not_proven",
    "test/test_engine_chain.py::test_policy_iteration_equals_the_general_lu_one_and_brute_force",
    "test/test_ros_nodes_inprocess.py::test_a_pose_replans_nothing_in_transit_on_a_patrol_mid_solve_when_off_or_after_the_goal",
    "test/test_engine_benchmarks.py::test_weighted_optimum_equals_storms",
    "test/test_docs_examples.py::test_shell_example_runs_as_the_page_says[cli.md:74]",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)
    # The slow cases first (stable: otherwise in file order), so that under parallel workers the
    # long ones start early and the short ones fill the gaps, instead of one long case ending the run alone.
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture(scope="session")
def ros_env() -> dict[str, str]:
    """The isolated ROS environment, as a dict to pass to `subprocess` (env=...)."""
    return dict(os.environ)


@pytest.fixture
def rclpy_context() -> Iterator[object]:
    """An initialised rclpy Context of its own, shut down after the test."""
    import rclpy  # a hard dependency: a missing rclpy must fail, not skip
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)


def _explanation(text: str = "I chose the fast route.", plan_id: int = 42, stamp_sec: int = 1234) -> object:
    from explainable_nav_msgs import msg

    qa = msg.QAValue(name="intrusiveness", kind="nonstandard", noun="intrusion", unit="", value=2.5,
                     event_levels=["none", "somewhat", "very"], event_values=[1.0, 0.5, 0.25])
    time_qa = msg.QAValue(name="time", kind="standard", noun="travel time", unit="second", value=61.5)
    step = msg.PolicyStep(state="l1,0.35", action="moveTo(l2)", location="l1", speed=0.35, action_type="moveTo",
                          target="l2", target_speed=0.0)
    step.position.x, step.position.y = 3.5, -1.25
    plan = msg.Plan(policy=[step], qa=[qa, time_qa], cost=7.75)
    alternative = msg.Alternative(plan=plan, improves="intrusiveness", gains=[qa], losses=[time_qa],
                                  proven_optimal=True)
    explanation = msg.Explanation(plan_id=plan_id, criterion="total", start="l1", goal="l9", solution=plan,
                                  alternatives=[alternative], already_best=["collision"],
                                  skipped=[msg.SkippedQA(qa="time", reason="infeasible", detail="no policy")],
                                  style="paper", text=text)
    explanation.header.frame_id = "map"
    explanation.header.stamp.sec = stamp_sec
    return explanation


@pytest.fixture
def make_explanation():
    """Factory: `make_explanation(text=..., plan_id=..., stamp_sec=...)` -> a populated Explanation."""
    return _explanation
