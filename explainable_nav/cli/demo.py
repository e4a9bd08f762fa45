"""`explainable-nav demo`: both ROS nodes on the embedded default floor, one goal, the explanation.

Named like ros/demo.py: the same demo at two levels, this the command, that the nodes it runs.
"""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo", help="run the planner and explainer on the default floor and explain one goal",
        description="Start the planner and explainer nodes in this process on the embedded floor (read from its "
        "map file, or published as map_server would: /map + area and density masks), set the start with "
        "/initialpose and send a goal on /goal_pose as RViz does, print the explanation, write an MCAP and exit. "
        "Runs on a random ROS_DOMAIN_ID on localhost unless ROS_DOMAIN_ID is set.")
    p.add_argument("--mission", metavar="FILE", help="a start -> goal mission (default: config/missions/default.yaml)")
    # 'file' is the default because its named locations make the explanation readable; 'topics'
    # runs the map_server path (a lattice roadmap, whose locations are grid positions).
    p.add_argument("--source", choices=("topics", "file"), default="file",
                   help="how the planner gets the floor: 'file' (default: the planner reads the map file; named "
                   "locations) or 'topics' (/map + area and density masks rendered from the map file, as "
                   "map_server publishes them; the planner builds a lattice roadmap)")
    p.add_argument("--spacing", type=float, default=1.0, help="roadmap spacing in metres (--source topics)")
    p.add_argument("--style", choices=("paper", "xplanning"), default="paper")
    p.add_argument("--record-dir", default="explainable_nav_logs", metavar="DIR",
                   help="where the MCAP file goes (default: %(default)s)")
    p.add_argument("--no-record", action="store_true", help="do not write an MCAP file")
    p.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the explanation")


def run(args: argparse.Namespace) -> int:
    from explainable_nav.cli import UserError
    from explainable_nav.ros.demo import isolate_ros_environment, run_demo

    if not args.spacing > 0:
        raise UserError(f"--spacing: {args.spacing} must be > 0 (metres)")
    where = isolate_ros_environment()
    result = run_demo(args.mission, source=args.source, style=args.style,
                      record_dir=None if args.no_record else args.record_dir, timeout=args.timeout,
                      spacing=args.spacing)
    print(f"# {result.start} -> {result.goal} (goal sent on /goal_pose; {where})")
    print("# routes: '->' a leg at half speed, '=>' at full speed\n")
    print(result.text)
    if result.mcap:
        print(f"\n# recorded to {result.mcap}")
    print(f"# done in {result.seconds:.1f} s")
    return 0
