"""Usage errors as one line: argparse prints its whole usage block above the error, four to six
lines a script must strip; here the error alone, with where to read the usage.

>>> import contextlib, io
>>> p = OneLineParser(prog="explainable-nav solve")
>>> _ = p.add_argument("--time-limit", type=float)
>>> err = io.StringIO()
>>> with contextlib.redirect_stderr(err):
...     try:
...         p.parse_args(["--time-limit", "abc"])
...     except SystemExit as exc:
...         print(exc.code)
2
>>> err.getvalue()
"explainable-nav solve: error: argument --time-limit: invalid float value: 'abc'; see explainable-nav solve --help\\n"
"""

from __future__ import annotations

import argparse
from typing import NoReturn

from explainable_nav.core.limits import clip


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit 2); its sub-parsers are
    of the same class (argparse makes them with ``type(parent)``)."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(clip(message).split())  # one line, even if an echoed value had newlines
        self.exit(2, f"{self.prog}: error: {text}; see {self.prog} --help\n")
