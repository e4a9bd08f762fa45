"""`explainable-nav recover IN.mcap [OUT.mcap]`: rewrite a cut-off recording (no summary: the
recorder was killed) into a file with summary and indexes that `mcap`, `rosbags` and `ros2 bag` open.

Every message that was on disk when the recorder stopped is kept (the recorder flushes every
second); the input is never changed. OUT defaults to IN.recovered.mcap beside it and must not exist.

Named like ros/recording/recover.py: the same recovery at two levels, this the command, that the rewrite it runs.
"""

from __future__ import annotations

import argparse
from typing import Any

from explainable_nav.cli import UserError


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("recover", help="make a cut-off MCAP recording readable by standard tools",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", metavar="IN.mcap", help="the recording, e.g. one left by a killed recorder")
    parser.add_argument("output", nargs="?", metavar="OUT.mcap",
                        help="the new file to write (default: IN.recovered.mcap beside IN)")
    return parser


def run(args: argparse.Namespace) -> int:
    from explainable_nav.ros.recording.recover import RecoverError, recover

    try:
        print(recover(args.source, args.output))
    except RecoverError as exc:
        raise UserError(str(exc)) from None
    return 0
