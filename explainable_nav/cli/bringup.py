"""`explainable-nav bringup`: the planner and the explainer in one process, for a robot.

It takes the arguments of ``launch/explainable_nav.launch.py`` (as options: ``params_file`` is
``--params-file``, ...) and ROS arguments after ``--ros-args``, as any ROS 2 executable does.

Named like ros/bringup.py: the same bringup at two levels, this the command, that the nodes it starts.
"""

from __future__ import annotations

import argparse
from typing import Sequence

#: Launch argument -> (bringup option, help). The launch file declares exactly these; a test keeps
#: the two in step.
ARGUMENTS = {
    "params_file": ("--params-file", "a ROS parameters file (repeatable), e.g. config/planner.yaml"),
    "namespace": ("--namespace", "the robot's namespace, e.g. robot1: every topic and service moves under it"),
    "use_sim_time": ("--use-sim-time", "true: both nodes take time from /clock (a simulator or a bag)"),
    "map_file": ("--map-file", "the planner's map file (instead of the map topic + masks)"),
    "record": ("--record", "true: record both nodes to one new MCAP file in record_dir"),
    "record_dir": ("--record-dir", "where the MCAP file goes (given alone, it also turns recording on)"),
    "autostart": ("--autostart", "true (default): both managed nodes configure and activate themselves; "
                  "false: they wait for a lifecycle manager's change_state"),
}


def _bool(text: str) -> bool:
    if text.lower() in ("true", "1", "yes", "on"):
        return True
    if text.lower() in ("false", "0", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"'{text}' is not true or false")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bringup", help="run the planner and explainer nodes in one process",
                              description="Run the planner and explainer nodes in one process until Ctrl-C, "
                              "with the arguments of launch/explainable_nav.launch.py. Parameters come from ROS "
                              "parameter files (config/planner.yaml, config/explainer.yaml) or --ros-args.",
                              epilog="example: explainable-nav bringup --namespace robot1 --map-file "
                              "config/maps/default_floor.yaml --ros-args -p snap_tolerance:=1.0 --log-level debug")
    p.add_argument(ARGUMENTS["params_file"][0], action="append", default=[], metavar="FILE",
                   help=ARGUMENTS["params_file"][1])
    p.add_argument(ARGUMENTS["namespace"][0], default="", metavar="NS", help=ARGUMENTS["namespace"][1])
    p.add_argument(ARGUMENTS["use_sim_time"][0], type=_bool, nargs="?", const=True, default=False,
                   metavar="BOOL", help=ARGUMENTS["use_sim_time"][1])
    p.add_argument(ARGUMENTS["map_file"][0], default="", metavar="FILE", help=ARGUMENTS["map_file"][1])
    p.add_argument(ARGUMENTS["record"][0], type=_bool, nargs="?", const=True, default=False, metavar="BOOL",
                   help=ARGUMENTS["record"][1])
    p.add_argument(ARGUMENTS["record_dir"][0], metavar="DIR", help=ARGUMENTS["record_dir"][1])
    p.add_argument(ARGUMENTS["autostart"][0], type=_bool, nargs="?", const=True, default=True, metavar="BOOL",
                   help=ARGUMENTS["autostart"][1])
    p.add_argument("ros_args", nargs=argparse.REMAINDER,
                   help="--ros-args and what follows go to ROS, e.g. --ros-args -p snap_tolerance:=1.0 "
                   "(a -p applies to both nodes; a parameters file can name one: /**/planner)")


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """``argv`` before ``--ros-args`` (ours) and from it on (ROS's), as ROS 2 executables split them;
    a ``--`` before ``--ros-args`` (the old spelling) is dropped.

    >>> split_ros_args(["bringup", "--ros-args", "-p", "planner:start:=lobby"])
    (['bringup'], ['--ros-args', '-p', 'planner:start:=lobby'])
    """
    argv = list(argv)
    if "--ros-args" not in argv:
        return argv, []
    i = argv.index("--ros-args")
    ours = argv[:i - 1] if i and argv[i - 1] == "--" else argv[:i]
    return ours, argv[i:]


def ros_arguments(args: argparse.Namespace) -> list[str]:
    """The ROS arguments (without ``--ros-args``) the options stand for."""
    from explainable_nav.cli import UserError
    from explainable_nav.core.documents import is_file

    out: list[str] = []
    for f in args.params_file:
        if not is_file(f):
            raise UserError(f"--params-file: '{f}' is not a file; give a ROS parameters YAML like config/planner.yaml")
        out += ["--params-file", f]
    if args.namespace:
        out += ["-r", f"__ns:=/{args.namespace.strip('/')}"]
    if args.use_sim_time:
        out += ["-p", "use_sim_time:=true"]
    if not args.autostart:
        out += ["-p", "autostart:=false"]
    extra = list(args.ros_args)
    if extra[:1] == ["--"]:
        extra = extra[1:]
    return out + (extra[1:] if extra[:1] == ["--ros-args"] else extra)


def run(args: argparse.Namespace) -> int:
    from explainable_nav.cli import UserError
    from explainable_nav.core.documents import is_file
    from explainable_nav.ros.bringup import run as bringup

    planner: dict[str, str] = {}
    if args.map_file:
        if not is_file(args.map_file):
            raise UserError(f"--map-file: '{args.map_file}' is not a file; give a map like "
                            "config/maps/default_floor.yaml")
        planner["map_file"] = args.map_file
    record_dir = args.record_dir or ("explainable_nav_logs" if args.record else None)
    return bringup(ros_arguments(args), record_dir, planner)
