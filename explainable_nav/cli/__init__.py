"""`explainable-nav` command line: one module per subcommand, each with ``add_parser`` and ``run``.

:data:`COMMANDS` is the one list of subcommands (name -> module): a new subcommand is a module
here plus a line there. Errors the user can fix (any
:class:`~explainable_nav.errors.ExplainableNavError`, :class:`UserError` among them, and a
missing file) become one line on stderr and exit 2.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Sequence

from explainable_nav.errors import ExplainableNavError, InputError

# name -> module under explainable_nav.cli; only the chosen one is imported, so `solve` never loads ROS.
COMMANDS = {
    "solve": "solve",
    "explain": "explain",
    "explain-change": "explain_change",
    "check-preference": "check_preference",
    "prefer": "prefer",
    "why-not": "why_not",
    "options": "options",
    "render": "render",
    "replay": "replay",
    "report": "report",
    "recover": "recover",
    "bringup": "bringup",
    "demo": "demo",
}


class UserError(InputError):
    """An error the user can fix; printed as one line, no traceback."""


def one_line(text: str) -> str:
    """``text`` with every character that could break the line or hide in a terminal (newlines,
    controls, separators: a file's names are echoed in errors) written as an escape."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)


def _load(name: str):
    return importlib.import_module(f"explainable_nav.cli.{COMMANDS[name]}")


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    from explainable_nav.cli.usage import OneLineParser

    parser = OneLineParser(prog="explainable-nav", description=__doc__.splitlines()[0])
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
        print(f"explainable-nav {args.command}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"explainable-nav {args.command}: error: out of memory; the model is too large for this machine, "
              "use a smaller model or map", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # the reader left (`... | head`): stop quietly, as other command-line tools do; stdout
        # goes to /dev/null so the interpreter's own flush at exit cannot fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:  # a bug, not the input: still one line; the traceback on request
        if os.environ.get("EXPLAINABLE_NAV_DEBUG"):
            raise
        print(f"explainable-nav {args.command}: internal error: {type(exc).__name__}: {one_line(str(exc))}; "
              "please report it (EXPLAINABLE_NAV_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
