"""What rosbag2's MCAP storage writes around a message: type names, ``ros2msg`` schemas, QoS YAML.

Shared by the recorder (writing) and replay (reading), so both agree on one convention:

- a type is named ``pkg/msg/Type``; its Python class is ``pkg.msg.Type``;
- a schema (encoding ``ros2msg``) is the installed ``.msg`` text of the type, then for every
  nested type (depth first, each once) a line of 80 ``=``, ``MSG: pkg/msg/Type`` and its text;
- a channel's ``offered_qos_profiles`` is a YAML list in Jazzy's string form
  (``history: keep_last``, ``reliability: reliable``, ...).

>>> from std_msgs.msg import String
>>> type_name(String)
'std_msgs/msg/String'
>>> message_definition("std_msgs/msg/String").splitlines()[-1]
'string data'
"""

from __future__ import annotations

import importlib
import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
PROFILE = "ros2"

# Types that are not messages in a .msg field declaration.
_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
})
_DELIMITER = "=" * 80
# rmw's "infinite" duration, as a Jazzy endpoint reports an unset deadline/lifespan/lease.
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


class SchemaError(LookupError):
    """A message type whose definition cannot be found or parsed."""


def type_name(msg_or_class: Any) -> str:
    """``pkg/msg/Type`` of a generated rclpy message instance or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    parts = cls.__module__.split(".")
    if len(parts) < 2 or parts[1] not in ("msg", "srv", "action"):
        raise SchemaError(f"{cls.__module__}.{cls.__name__} is not a generated ROS message class")
    return f"{parts[0]}/{parts[1]}/{cls.__name__}"


def message_class(name: str) -> type:
    """The Python class of ``pkg/msg/Type`` (``importlib`` of ``pkg.msg``; no rosidl_runtime_py)."""
    package, kind, cls = _split(name)
    try:
        module = importlib.import_module(f"{package}.{kind}")
        return getattr(module, cls)
    except (ImportError, AttributeError) as exc:
        raise SchemaError(f"message type {name!r} is not installed (import {package}.{kind}: {exc})") from None


def _split(name: str) -> tuple[str, str, str]:
    parts = name.split("/")
    if len(parts) == 3 and all(parts):
        return parts[0], parts[1], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], "msg", parts[1]
    raise SchemaError(f"bad message type name {name!r}: expected pkg/msg/Type")


def _prefixes() -> list[Path]:
    """Where installed packages live: AMENT_PREFIX_PATH, then this interpreter's prefix."""
    found = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if Path(sys.prefix) not in found:
        found.append(Path(sys.prefix))
    return found


def _module_prefixes(package: str) -> list[Path]:
    """The folders above where ``package``'s Python module is imported from: a colcon install
    space keeps each package under its own prefix (``install/<pkg>/lib/python3.X/site-packages``),
    which is on ``sys.path`` but, with AMENT_PREFIX_PATH unset or elsewhere, on no index path."""
    import importlib.util

    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return []
    if spec is None or not spec.origin:
        return []
    return list(Path(spec.origin).resolve().parents)


def share_directory(package: str) -> Path:
    """The ``share/<package>`` directory of an installed package, per the ament resource index.

    The pip-installed ROS wheels keep their ament index under ``sys.prefix``, and a shell that did
    not source a setup file has no AMENT_PREFIX_PATH; so after ament_index_python's own search
    (which reads AMENT_PREFIX_PATH only) the same index is looked up under ``sys.prefix``, then
    above the package's own Python module (a colcon install space). The environment is never modified: other threads may be reading it or spawning processes.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory(package))
    except (PackageNotFoundError, OSError, LookupError, ValueError):
        pass
    for prefix in (Path(sys.prefix), *_module_prefixes(package)):
        marker = prefix / "share" / "ament_index" / "resource_index" / "packages" / package
        if marker.is_file():
            return prefix / "share" / package
    raise SchemaError(
        f"ROS package {package!r} is not installed (searched the ament index of "
        f"{', '.join(map(str, _prefixes()))}); install it or source its setup file")


@lru_cache(maxsize=None)
def _definition_text(name: str) -> str:
    package, kind, cls = _split(name)
    path = share_directory(package) / kind / f"{cls}.msg"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SchemaError(f"no definition for {name!r}: {exc}") from None


def _field_type(line: str) -> str | None:
    """The base type of a field or constant declaration (``None`` for blank/comment lines)."""
    tokens = line.split("#", 1)[0].split()
    if len(tokens) < 2:
        return None
    # Strip array ("[]", "[3]", "[<=3]") and string bound ("<=8") suffixes.
    return re.sub(r"(<=\d+)?(\[[^\]]*\])?$", "", tokens[0])


def _qualified(field_type: str, package: str) -> str:
    if field_type == "Header":  # the one implicit type ROS 1 .msg files still use
        return "std_msgs/msg/Header"
    parts = field_type.split("/")
    if len(parts) == 1:
        return f"{package}/msg/{parts[0]}"
    return f"{parts[0]}/msg/{parts[-1]}"


def dependencies(name: str) -> list[str]:
    """The nested message types of ``name``, depth first, each once (``pkg/msg/Type``)."""
    order: list[str] = []

    def visit(current: str) -> None:
        package = _split(current)[0]
        for line in _definition_text(current).splitlines():
            field_type = _field_type(line)
            if field_type is None or field_type in _PRIMITIVES:
                continue  # constants are always primitive, so they end here too
            nested = _qualified(field_type, package)
            if nested not in order and nested != name:
                order.append(nested)
                visit(nested)

    visit(name)
    return order


@lru_cache(maxsize=None)
def message_definition(name: str) -> str:
    """The ``ros2msg`` schema text of ``pkg/msg/Type``, dependencies concatenated as rosbag2 does."""
    parts = [_definition_text(name).rstrip("\n") + "\n"]
    for nested in dependencies(name):
        parts.append(f"{_DELIMITER}\nMSG: {nested}\n{_definition_text(nested).rstrip(chr(10))}\n")
    return "".join(parts)


@lru_cache(maxsize=None)
def type_hash(name: str) -> str | None:
    """The RIHS01 type hash the wheels install beside the .msg (``None`` if not shipped)."""
    package, kind, cls = _split(name)
    try:
        data = json.loads((share_directory(package) / kind / f"{cls}.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, SchemaError):
        return None
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == name:
            return entry.get("hash_string")
    return None


def _duration(duration: Any) -> dict[str, int]:
    nanoseconds = int(duration.nanoseconds)
    if nanoseconds <= 0:
        return dict(_INFINITE)
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}


def qos_to_dict(profile: Any) -> dict[str, Any]:
    """One entry of ``offered_qos_profiles`` (Jazzy string form) from an rclpy ``QoSProfile``."""
    return {
        "history": profile.history.name.lower(),
        "depth": int(profile.depth),
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": _duration(profile.deadline),
        "lifespan": _duration(profile.lifespan),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def qos_yaml(profile: Any) -> str:
    """``offered_qos_profiles`` metadata value for one publisher with ``profile``."""
    return yaml.safe_dump([qos_to_dict(profile)], sort_keys=False)


def qos_from_yaml(text: str) -> Any:
    """The rclpy ``QoSProfile`` of the first offered profile in rosbag2 metadata (string or int form).

    Falls back to rclpy's default (keep_last 10, reliable, volatile) when the metadata is empty.
    """
    from rclpy.duration import Duration
    from rclpy.qos import (QoSDurabilityPolicy, QoSHistoryPolicy, QoSLivelinessPolicy, QoSProfile,
                           QoSReliabilityPolicy)

    try:
        entries = yaml.safe_load(text) if text else None
    except yaml.YAMLError as exc:
        raise SchemaError(f"offered_qos_profiles is not YAML: {exc}") from None
    if not entries:
        return QoSProfile(depth=10)
    entry = entries[0]

    def policy(enum: Any, key: str, default: Any) -> Any:
        value = entry.get(key, default)
        if isinstance(value, int):
            return enum(value)
        try:
            return enum[str(value).upper()]
        except KeyError:
            raise SchemaError(f"offered_qos_profiles: unknown {key} {value!r}") from None

    def duration(key: str) -> Duration:
        value = entry.get(key) or {}
        sec, nsec = int(value.get("sec", 0)), int(value.get("nsec", 0))
        if (sec, nsec) == (_INFINITE["sec"], _INFINITE["nsec"]):
            return Duration()
        return Duration(seconds=sec, nanoseconds=nsec)

    history = policy(QoSHistoryPolicy, "history", "keep_last")
    depth = int(entry.get("depth", 10)) or 1
    profile = QoSProfile(history=history, depth=depth,
                         reliability=policy(QoSReliabilityPolicy, "reliability", "reliable"),
                         durability=policy(QoSDurabilityPolicy, "durability", "volatile"),
                         liveliness=policy(QoSLivelinessPolicy, "liveliness", "automatic"))
    profile.deadline = duration("deadline")
    profile.lifespan = duration("lifespan")
    profile.liveliness_lease_duration = duration("liveliness_lease_duration")
    profile.avoid_ros_namespace_conventions = bool(entry.get("avoid_ros_namespace_conventions", False))
    return profile
