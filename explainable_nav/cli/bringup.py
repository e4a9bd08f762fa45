"""`explainable-nav bringup`: the planner and the explainer in one process, for a robot."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bringup", help="run the planner and explainer nodes in one process",
                              description="Run the planner and explainer nodes in one process until Ctrl-C. "
                              "Parameters come from ROS parameter files (config/planner.yaml, "
                              "config/explainer.yaml) or --ros-args.")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE",
                   help="a ROS parameters file (repeatable), e.g. config/planner.yaml")
    p.add_argument("--record-dir", metavar="DIR",
                   help="record both nodes to one new MCAP file in DIR (default: each node's 'record' parameter)")
    # An option, not only a positional: argparse refuses a bare `--ros-args` as an unknown option.
    p.add_argument("--ros-args", dest="ros_options", nargs=argparse.REMAINDER, default=[],
                   help="anything after --ros-args is passed to ROS, e.g. --ros-args -p map_file:=FILE")
    p.add_argument("ros_args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from explainable_nav.cli import UserError
    from explainable_nav.ros.bringup import run as bringup

    ros_args: list[str] = []
    for f in args.params_file:
        if not Path(f).is_file():
            raise UserError(f"--params-file: '{f}' is not a file; give a ROS parameters YAML like config/planner.yaml")
        ros_args += ["--params-file", f]
    extra = list(args.ros_args) or (["--ros-args", *args.ros_options] if args.ros_options else [])
    if extra and extra[0] == "--ros-args":
        extra = extra[1:]
    return bringup(ros_args + extra, args.record_dir)
