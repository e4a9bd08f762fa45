"""`explainable-nav replay LOG.mcap [LOG.mcap ...]`: the recorded explanations in time order, with timestamps.

Several files (e.g. the planner's and the explainer's, when they ran as separate processes) are
read as one recording: merged in time order, a message both recorded (one's output, the other's
input) taken once.

``--publish`` republishes every recorded topic (or ``--topic`` ones) at the recorded rate, times
``--rate``, with each topic's recorded QoS — for RViz or Foxglove. ``--replan`` solves the recorded
inputs again and reports any explanation that differs from the recorded one (exit status 1 then).

Named like ros/recording/replay.py: the same replay at two levels, this the command, that the reader it runs.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from explainable_nav.cli import UserError


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("replay", help="print, republish or re-plan an MCAP recording",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("logs", nargs="+", metavar="LOG.mcap",
                        help="a recording written by the nodes (or ros2 bag -s mcap); several files of one run "
                        "are merged in time order")
    parser.add_argument("--publish", action="store_true", help="republish the recorded topics with rclpy")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor for --publish (2 = twice as fast)")
    parser.add_argument("--topic", action="append", dest="topics", metavar="TOPIC",
                        help="with --publish: only this topic (repeatable)")
    parser.add_argument("--wait", type=float, default=0.0, metavar="SECONDS",
                        help="with --publish: wait up to SECONDS for a subscriber on every topic first")
    parser.add_argument("--replan", action="store_true",
                        help="re-solve the recorded inputs and report explanations that differ")
    parser.add_argument("--quiet", action="store_true", help="do not print the recorded explanations")
    return parser


def run(args: argparse.Namespace) -> int:
    from explainable_nav.ros.recording import replay
    if not args.rate > 0:
        raise UserError(f"--rate {args.rate}: must be > 0 (1 = recorded speed, 2 = twice as fast)")
    if (args.topics or args.wait) and not args.publish:
        raise UserError("--topic and --wait only apply with --publish")
    if args.wait < 0:
        raise UserError(f"--wait {args.wait}: must be >= 0 seconds")
    try:
        recordings = [replay.read_recording(log) for log in args.logs]
        for one in recordings:
            if one.truncated:
                print(f"explainable-nav replay: warning: {one.path} has no summary (the recorder was killed?); "
                      f"showing the {len(one.messages)} message(s) it had written", file=sys.stderr, flush=True)
        recording = replay.merge(recordings)
        if not args.quiet:
            print(replay.format_explanations(recording, replay.explanations(recording)), flush=True)
        status = 0
        if args.replan:
            compared, differences = replay.replan_differences(recording)
            print(replay.format_differences(recording, compared, differences), flush=True)
            status = 1 if differences or not compared else 0  # a check that compared nothing is no pass
        if args.publish:
            count = _publish(recording, args)
            print(f"published {count} message(s) from {recording.name}", flush=True)
        return status
    except replay.ReplayError as exc:
        raise UserError(str(exc)) from None
    except replay.schemas.SchemaError as exc:
        raise UserError(f"{', '.join(args.logs)}: {exc}") from None


def _publish(recording: Any, args: argparse.Namespace) -> int:
    import rclpy

    from explainable_nav.ros.recording import replay
    rclpy.init(args=[sys.argv[0]])
    try:
        return replay.publish(recording, rate=args.rate, topics=args.topics, wait_for_subscribers=args.wait)
    finally:
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":  # pragma: no cover - `python -m explainable_nav.cli.replay` convenience
    from explainable_nav.cli import main

    sys.exit(main(["replay", *sys.argv[1:]]))
