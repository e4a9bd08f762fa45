"""One guard for every callback of both nodes: no message, parameter or request kills a node.

rclpy lets an exception from a callback escape the executor's ``spin_once`` and end the
process, so each subscription, timer, guard condition and service callback is wrapped here: a
failure becomes one line (the caller's ``report``, e.g. an ERROR status) and the node keeps
serving. ``MemoryError`` and ``RecursionError`` are caught too: an absurd input (a grid of
resolution 1e30, a deep structure) must cost one answer, not the robot's planner.

A callback still running when Ctrl-C shuts the context down fails on its next publish
("publisher's context is invalid"): with ``alive`` (the node's ``context.ok``) such a failure is
shutdown, logged at debug level, not an error line at every Ctrl-C.

>>> seen = []
>>> cb = guarded(seen.append, "map", lambda msg: 1 / msg)
>>> cb(0), seen
(None, ['map: internal error: ZeroDivisionError: division by zero'])
>>> guarded(seen.append, "plan", lambda msg: 1 / msg, alive=lambda: False)(0), len(seen)
(None, 1)
"""

from __future__ import annotations

import functools
import logging
import traceback
from typing import Any, Callable, TypeVar

from explainable_nav.core.limits import clip
from explainable_nav.errors import ExplainableNavError

#: The longest refusal a status, log line or reply carries (a map's list of locations may be long)
MESSAGE_LIMIT = 2000

T = TypeVar("T")
_log = logging.getLogger(__name__)


def failure_reason(exc: BaseException) -> str:
    """What a refusal says: an :class:`~explainable_nav.errors.ExplainableNavError`'s own words
    (bad input, or a service not there yet), anything else as an internal error."""
    if isinstance(exc, ExplainableNavError):
        # each echoed client string is cut where it is quoted; this bounds any that were not
        return clip(str(exc), MESSAGE_LIMIT)
    return f"internal error: {type(exc).__name__}: {clip(str(exc), 300)}"


def guarded(report: Callable[[str], Any], what: str, callback: Callable[..., T],
            alive: Callable[[], bool] | None = None) -> Callable[..., T | None]:
    """``callback`` that reports any exception as ``"<what>: <reason>"`` and returns None; one
    raised once ``alive()`` is False (the node shutting down) is not reported."""
    @functools.wraps(callback)
    def run(*args: Any) -> T | None:
        try:
            return callback(*args)
        except Exception as exc:  # noqa: BLE001 - the guard's whole point
            _log.debug("%s failed:\n%s", what, traceback.format_exc())
            if _shut_down(alive):
                return None
            try:
                report(f"{what}: {failure_reason(exc)}")
            except Exception:  # noqa: BLE001 - reporting must never be what kills the node
                _log.error("%s: %s (and reporting it failed)", what, failure_reason(exc))
            return None
    return run


def guarded_service(log: Callable[[str], Any], what: str, callback: Callable[[Any, Any], Any],
                    alive: Callable[[], bool] | None = None) -> Callable[[Any, Any], Any]:
    """A service callback that always answers: an exception becomes ``success = False`` with its
    reason in ``message`` (both fields every service of this package has); logged unless
    ``alive()`` says the node is shutting down."""
    @functools.wraps(callback)
    def serve(request: Any, response: Any) -> Any:
        try:
            return callback(request, response)
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back
            response.success, response.message = False, failure_reason(exc)
            if _shut_down(alive):
                return response
            try:
                log(f"{what}: {response.message}")
            except Exception:  # noqa: BLE001
                pass
            return response
    return serve


def _shut_down(alive: Callable[[], bool] | None) -> bool:
    """The node's context is gone (or asking fails: it is being torn down)."""
    if alive is None:
        return False
    try:
        return not alive()
    except Exception:  # noqa: BLE001
        return True
