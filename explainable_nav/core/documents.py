"""The one reader of every JSON and YAML document: MDP files, maps, missions, profiles, domains, policies.

It refuses, each with one line naming the file (and the line or the field) and the fix:
a path that is not a regular file (a folder, a FIFO, a device) before reading it; a file
over the size limit; text that is not UTF-8; bad syntax; a key given twice (JSON and
YAML alike); nesting deeper than the depth limit and YAML aliases that would expand past
the alias limit (both checked on the token stream, before anything is built); numbers a
float cannot hold (``NaN``, ``1e400``, a 400-digit integer); strings that cannot be
written as UTF-8 (a lone surrogate); and values JSON has no word for (YAML dates, sets,
binary). What it returns is plain JSON data: dicts, lists, str, int, float, bool, None.

The limits are in :mod:`explainable_nav.core.limits` (``EXPLAINABLE_NAV_MAX_FILE_MB``,
``EXPLAINABLE_NAV_MAX_DEPTH``, ``EXPLAINABLE_NAV_MAX_ALIAS_NODES``). YAML goes through
libyaml (``yaml.CSafeLoader``) when PyYAML has it, else the pure-Python SafeLoader.
"""

from __future__ import annotations

import errno
import functools
import json
import math
import os
import re
import stat
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from explainable_nav.core.limits import clip, limit, over_limit
from explainable_nav.errors import ModelError

JSON_SUFFIXES = (".json",)
YAML_SUFFIXES = (".yaml", ".yml")
# 308 digits is the most a float can hold (1.8e308); anything longer is refused, not rounded to inf
MAX_INT_DIGITS = 308
_MAX_INT = 10 ** MAX_INT_DIGITS

_FILE_KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
               (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


class BadNumber:
    """A JSON number literal a float cannot hold, kept so the error can name its place."""

    def __init__(self, text: str, why: str) -> None:
        self.text = text
        self.why = why


class _DuplicateKeys(dict):
    """An object whose keys repeat (json keeps the last silently); the value check reports it."""

    duplicates: tuple[str, ...] = ()


# --- the file system ------------------------------------------------------------------

def _os_problem(path: Path, exc: OSError) -> str:
    if isinstance(exc, FileNotFoundError):
        return f"{path}: no such file; check the path"
    if isinstance(exc, NotADirectoryError):
        return f"{path}: a part of the path is a file, not a folder; check the path"
    if isinstance(exc, PermissionError):
        return f"{path}: permission denied; make the file readable (chmod +r) or give another path"
    if exc.errno == errno.ELOOP:
        return f"{path}: too many levels of symbolic links (a symlink loop?); point the link at a real file"
    if exc.errno == errno.ENAMETOOLONG:
        return f"{path}: the name is too long for the file system; use a shorter path"
    return f"{path}: cannot read ({exc.strerror or exc}); check the path"


def is_file(path: str | Path) -> bool:
    """``Path.is_file()``, but False (not an exception) for a name the OS refuses (too long, a NUL
    byte): no file can have it, so the caller's "no such file" with its fix is the right answer.

    >>> is_file("x" * 5000), is_file("a\\0b")
    (False, False)
    """
    return _stat_says(path, stat.S_ISREG)


def is_dir(path: str | Path) -> bool:
    """``Path.is_dir()`` with :func:`is_file`'s rule for refused names."""
    return _stat_says(path, stat.S_ISDIR)


def exists(path: str | Path) -> bool:
    """``Path.exists()`` with :func:`is_file`'s rule for refused names."""
    return _stat_says(path, lambda mode: True)


def _stat_says(path: str | Path, test: Callable[[int], bool]) -> bool:
    try:
        return test(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def _refuse_irregular(path: Path, mode: int, error: type[ModelError]) -> None:
    if stat.S_ISDIR(mode):
        raise error(f"{path}: is a directory; give a .json or .yaml file")
    if not stat.S_ISREG(mode):
        kind = next((name for test, name in _FILE_KINDS if test(mode)), "not a regular file")
        raise error(f"{path}: is {kind}, not a regular file; give a regular .json or .yaml file")


def read_bytes(path: str | Path, error: type[ModelError] = ModelError) -> bytes:
    """The bytes of a regular file under the size limit; anything else is refused before it is read."""
    p = Path(path)
    max_bytes = limit("max_file_mb") * 1024 * 1024
    try:
        _refuse_irregular(p, os.stat(p).st_mode, error)
        # O_NONBLOCK: if the path became a FIFO since the stat, opening it must not wait for a writer
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(_os_problem(p, exc)) from None
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        _refuse_irregular(p, st.st_mode, error)
        if st.st_size > max_bytes:
            raise error(f"{p}: {st.st_size / 2**20:.1f} MB: " + over_limit("max_file_mb", "the file"))
        try:
            data = f.read(max_bytes + 1)
        except OSError as exc:
            raise error(_os_problem(p, exc)) from None
    if len(data) > max_bytes:  # grew while read
        raise error(f"{p}: " + over_limit("max_file_mb", "the file"))
    return data


def _line_col(data: bytes | str, offset: int) -> tuple[int, int]:
    line = data.count(b"\n" if isinstance(data, bytes) else "\n", 0, offset) + 1
    start = data.rfind(b"\n" if isinstance(data, bytes) else "\n", 0, offset) + 1
    return line, offset - start + 1


def decode(path: Path, data: bytes, error: type[ModelError] = ModelError) -> str:
    try:
        return data.decode("utf-8-sig")  # -sig: tolerate the byte-order mark some editors write
    except UnicodeDecodeError as exc:
        line, col = _line_col(data, exc.start)
        raise error(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line} column {col}, "
                    f"byte {exc.start}); save the file as UTF-8") from None


# --- nesting and aliases, before anything is built --------------------------------------

# a JSON string literal (JSON strings hold no raw newline, so removing them keeps line numbers)
_JSON_STRING = re.compile(r'"(?:[^"\\\n]|\\.)*"')


def _max_depth(text: str) -> tuple[int, int]:
    """The deepest nesting of brackets in ``text`` and the offset where it is first reached."""
    b = np.frombuffer(text.encode("latin-1", "replace"), dtype=np.uint8)
    opens = (b == ord("[")) | (b == ord("{"))
    where = np.flatnonzero(opens | (b == ord("]")) | (b == ord("}")))
    if not where.size:
        return 0, 0
    depth = np.cumsum(np.where(opens[where], 1, -1))
    i = int(np.argmax(depth))
    return int(depth[i]), int(where[i])


def _check_json_depth(path: Path, text: str, error: type[ModelError]) -> None:
    max_depth = limit("max_depth")
    if text.count("[") + text.count("{") <= max_depth:
        return
    bare = _JSON_STRING.sub('""', text)  # a bracket inside a string does not nest
    depth, offset = _max_depth(bare)
    if depth > max_depth:
        line, col = _line_col(bare, offset)
        raise error(f"{path}:{line}:{col}: nesting too deep: " + over_limit("max_depth", "the depth here"))


def _yaml_problem(path: Path, mark: Any, text: str) -> str:
    return f"{path}:{mark.line + 1}:{mark.column + 1}: {text}" if mark is not None else f"{path}: {text}"


def _check_yaml_events(path: Path, text: str, error: type[ModelError]) -> None:
    """Depth and alias expansion from libyaml's event stream, which is built without recursion."""
    max_depth, max_alias = limit("max_depth"), limit("max_alias_nodes")
    stack: list[list] = []  # per open collection: [expanded size, anchor]
    anchors: dict[str, int] = {}
    added = 0
    for ev in yaml.parse(text, Loader=_loader()):
        if isinstance(ev, yaml.CollectionStartEvent):
            stack.append([1, ev.anchor])
            if len(stack) > max_depth:
                raise error(_yaml_problem(path, ev.start_mark, "nesting too deep: "
                                          + over_limit("max_depth", "the depth here")))
            continue
        if isinstance(ev, yaml.CollectionEndEvent):
            size, anchor = stack.pop()
        elif isinstance(ev, yaml.ScalarEvent):
            size, anchor = 1, ev.anchor
        elif isinstance(ev, yaml.AliasEvent):
            if any(open_anchor == ev.anchor for _, open_anchor in stack):
                # `&a [*a]`: a value that contains itself, which the readers below would walk forever
                raise error(_yaml_problem(path, ev.start_mark, f"alias *{clip(ev.anchor)} is inside the value "
                                          f"&{clip(ev.anchor)} it names (a value that contains itself); "
                                          "write the value out instead"))
            size, anchor = anchors.get(ev.anchor, 1), None
            added += size
            if added > max_alias:
                raise error(_yaml_problem(path, ev.start_mark, f"alias *{ev.anchor} expands too far: "
                                          + over_limit("max_alias_nodes", f"{added} values")))
        else:
            continue
        if anchor is not None:
            anchors[anchor] = size
        if stack:
            stack[-1][0] += size


# --- parsing --------------------------------------------------------------------------

class _JsonHooks:
    """json.loads hooks that keep what JSON data may not hold as markers (so the error can name
    its field) and remember whether they kept any, so clean files skip the walk over every value."""

    def __init__(self) -> None:
        self.marked = False

    def object(self, pairs: list[tuple[str, Any]]) -> dict:
        out = dict(pairs)
        if len(out) < len(pairs):
            seen: set[str] = set()
            out = _DuplicateKeys(out)
            out.duplicates = tuple(k for k, _ in pairs if k in seen or seen.add(k))
            self.marked = True
        return out

    def float(self, text: str) -> float | BadNumber:
        v = float(text)
        if math.isfinite(v):
            return v
        self.marked = True
        return BadNumber(text, "is beyond the largest number a float holds (1.8e308)")

    def int(self, text: str) -> int | BadNumber:
        if len(text) <= MAX_INT_DIGITS:
            return int(text)
        self.marked = True
        return BadNumber(f"an integer of {len(text.lstrip('-'))} digits",
                         "is beyond the largest number a float holds (1.8e308)")

    def constant(self, text: str) -> BadNumber:
        self.marked = True
        return BadNumber(text, "is not a number JSON allows")


# a \ud800-\udfff escape, the only way a JSON text read as UTF-8 can hold a surrogate
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")


def _parse_json(path: Path, text: str, error: type[ModelError]) -> Any:
    _check_json_depth(path, text, error)
    hooks = _JsonHooks()
    try:
        data = json.loads(text, parse_constant=hooks.constant, parse_float=hooks.float, parse_int=hooks.int,
                          object_pairs_hook=hooks.object)
    except json.JSONDecodeError as exc:
        raise error(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}; fix the syntax") from None
    except RecursionError:  # only if the depth limit was raised past what Python's parser can nest
        raise error(f"{path}: nesting too deep for the parser; lower {over_limit('max_depth', 'it')}") from None
    if hooks.marked or _SURROGATE_ESCAPE.search(text):
        check_values(data, str(path), error)
    return data


@functools.lru_cache(maxsize=1)
def _loader() -> type:
    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when PyYAML was built with it

    class Loader(base):  # type: ignore[misc, valid-type]
        """A safe loader that refuses repeated keys (PyYAML keeps the last silently)."""

    def construct_map(loader: Any, node: Any) -> dict:
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = loader.construct_object(key_node, deep=True)
            try:
                repeated = key in seen
                seen.add(key)
            except TypeError:  # unhashable key: construct_mapping reports it
                continue
            if repeated:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} appears twice; keep one", key_node.start_mark)
        return loader.construct_mapping(node, deep=True)

    Loader.add_constructor("tag:yaml.org,2002:map", construct_map)
    return Loader


def _parse_yaml(path: Path, text: str, error: type[ModelError]) -> Any:
    try:
        _check_yaml_events(path, text, error)
        data = yaml.load(text, Loader=_loader())
    except ModelError:
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = " ".join(str(exc.problem or exc.context or "syntax error").split())
        line = f" at line {mark.line + 1}" if mark is not None else ""
        raise error(_yaml_problem(path, mark, f"invalid YAML: {problem} (not valid YAML{line}); "
                                              "fix the syntax")) from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: invalid YAML: {' '.join(str(exc).split())}; fix the syntax") from None
    except (ValueError, OverflowError):  # Python refuses to convert an integer of more than 4300 digits
        raise error(f"{path}: an integer too long to read (over 4300 digits); use a number below 1.8e308 "
                    "or quote it") from None
    check_values(data, str(path), error)
    return data


# --- the values -----------------------------------------------------------------------

def _place(path: tuple) -> str:
    """('transitions', (3, 'next')) -> 'transitions[3].next'; built only for an error."""
    keys: list[Any] = []
    while path:
        path, key = path
        keys.append(key)
    out = ""
    for key in reversed(keys):
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else str(key))
    return out or "top level"


def _kind(value: Any) -> str:
    return {"date": "a date", "datetime": "a date and time", "set": "a set", "bytes": "binary data"}.get(
        type(value).__name__, type(value).__name__)


def check_values(data: Any, source: str, error: type[ModelError] = ModelError) -> None:
    """Refuse what plain JSON data cannot hold, naming the field: repeated keys, numbers a float
    cannot hold, strings that are not writable as UTF-8, and YAML-only values."""
    stack: list[tuple[Any, tuple]] = [(data, ())]

    def fail(path: tuple, problem: str) -> None:
        raise error(f"{source}: {_place(path)}: {problem}")

    while stack:
        value, path = stack.pop()
        t = type(value)
        if t is str:
            if not value.isascii():
                try:
                    value.encode("utf-8")
                except UnicodeEncodeError:
                    fail(path, f"{ascii(value)[:60]} holds a lone surrogate (an unpaired \\ud800-\\udfff), "
                               "which is not text; fix the escape")
        elif t is float:
            if not math.isfinite(value):
                fail(path, f"{value!r} is not a finite number; use a finite number")
        elif t is int:
            if abs(value) > _MAX_INT:
                fail(path, "an integer beyond the largest number a float holds (1.8e308); use a smaller number")
        elif value is None or t is bool:
            pass
        elif t is BadNumber:
            fail(path, f"{value.text} {value.why}; use a finite number")
        elif isinstance(value, dict):
            dups = getattr(value, "duplicates", ())
            if dups:
                fail(path, f"key '{dups[0]}' appears twice; keep one")
            for k, v in value.items():
                if type(k) is str and not k.isascii():
                    stack.append((k, (path, k)))
                stack.append((v, (path, k)))
        elif t is list:
            stack.extend((v, (path, i)) for i, v in enumerate(value))
        else:
            fail(path, f"{_kind(value)} is not a plain JSON value (text, number, list, object); quote it")


def read_document(path: str | Path, *, error: type[ModelError] = ModelError,
                  other_suffix: str | None = None) -> Any:
    """The plain data of a JSON (``.json``) or YAML (``.yaml``, ``.yml``) file.

    ``other_suffix`` ("json" or "yaml") reads any other suffix as that format; None refuses it.
    Every refusal is one ``error`` line naming the file and, where there is one, the line or the field.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in JSON_SUFFIXES:
        kind = "json"
    elif suffix in YAML_SUFFIXES:
        kind = "yaml"
    elif other_suffix is not None:
        kind = other_suffix
    else:
        raise error(f"{p}: unknown file type '{suffix}'; name the file *.json, *.yaml or *.yml")
    text = decode(p, read_bytes(p, error), error)
    parse: Callable[[Path, str, type[ModelError]], Any] = _parse_json if kind == "json" else _parse_yaml
    return parse(p, text, error)


__all__ = ["read_document", "read_bytes", "decode", "check_values", "JSON_SUFFIXES", "YAML_SUFFIXES"]
