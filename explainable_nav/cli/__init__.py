"""`explainable-nav` command line: one module per subcommand, each with ``add_parser`` and ``run``.

:data:`COMMANDS` is the one list of subcommands (name -> module): a new subcommand is a module
here plus a line there. Errors the user can fix (any
:class:`~explainable_nav.errors.ExplainableNavError`, :class:`UserError` among them, and a
missing file) become one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Sequence

from explainable_nav.errors import ExplainableNavError, InputError

# name -> module under explainable_nav.cli; only the chosen one is imported, so `solve` never loads ROS.
COMMANDS = {
    "solve": "solve",
    "explain": "explain",
    "check-preference": "check_preference",
    "render": "render",
    "replay": "replay",
    "bringup": "bringup",
    "demo": "demo",
}


class UserError(InputError):
    """An error the user can fix; printed as one line, no traceback."""


def _load(name: str):
    return importlib.import_module(f"explainable_nav.cli.{COMMANDS[name]}")


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="explainable-nav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    wanted = argv[0] if argv and argv[0] in COMMANDS else None
    for name in COMMANDS:
        if wanted is None or name == wanted:
            try:
                _load(name).add_parser(sub)
            except ModuleNotFoundError as exc:
                if not exc.name or not exc.name.startswith("explainable_nav.cli"):
                    raise
                sub.add_parser(name, help="(not available in this build)")
        else:
            sub.add_parser(name, add_help=False)
    if wanted == "bringup":  # ROS arguments follow --ros-args, as for any ROS 2 executable
        from explainable_nav.cli.bringup import split_ros_args

        ours, ros = split_ros_args(argv)
        args = parser.parse_args(ours)
        args.ros_args = ros
    else:
        args = parser.parse_args(argv)
    try:
        return int(_load(args.command).run(args) or 0)
    except (ExplainableNavError, FileNotFoundError, IsADirectoryError) as exc:
        print(f"explainable-nav {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # the reader left (`... | head`): stop quietly, as other command-line tools do; stdout
        # goes to /dev/null so the interpreter's own flush at exit cannot fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
