"""The planner's request lifecycle in one place, without ROS: who is being solved, who waits.

Every way in — an action goal, a ``goal_pose`` message, a re-plan (map, mask, parameter, pose)
— becomes one :class:`Request` through :meth:`Requests.submit`, which gives it the next plan id
and supersedes the request before it (as Nav2's planner server aborts an older goal for a newer
one). The solver thread :meth:`~Requests.take`\\ s the pending request, asks
:meth:`~Requests.stopped` between stages (superseded, cancelled or closing), :meth:`~Requests.claim`\\ s
it before it publishes the plan, and ends it with :meth:`~Requests.finish`. A caller that wants the outcome (an action goal) passes ``on_end``:
it is called exactly once, with the :class:`Outcome`, when the request is solved, fails, is
superseded or is cancelled, whichever comes first. Once claimed, a request's plan is being
published: a newer request or a cancel no longer ends its waiter, which hears DONE (a goal
succeeds exactly when its plan is published, never "preempted" beside a published plan).

>>> q = Requests()
>>> ends = []
>>> a = q.submit(lambda plan_id, supersedes: plan_id, on_end=ends.append)
>>> b = q.submit(lambda plan_id, supersedes: (plan_id, supersedes))
>>> a, b, [(e.code, e.plan_id) for e in ends], q.take()
(1, (2, 1), [('preempted', 1)], (2, 1))
>>> q.stopped(1), q.stopped(2), q.busy
(True, False, True)
>>> q.finish(2, Outcome("done", 2)); q.busy
False
"""

from __future__ import annotations

import contextlib
import threading
from dataclasses import dataclass
from typing import Any, Callable, Generic, Iterator, TypeVar

from explainable_nav.errors import ExplainableNavError, InputError, ServiceUnavailable

R = TypeVar("R")

#: Outcome codes; the action maps each to its result's ``error_code``.
DONE, FAILED, PREEMPTED, CANCELLED, CLOSED = "done", "failed", "preempted", "cancelled", "closed"


#: Why a request failed, for the action's error code (the names of its constants, lower case).
NO_MAP, START_OUTSIDE_MAP, GOAL_OUTSIDE_MAP = "no_map", "start_outside_map", "goal_outside_map"
NO_VALID_PATH, TIMEOUT, INVALID_REQUEST, UNKNOWN = "no_valid_path", "timeout", "invalid_request", "unknown"


@contextlib.contextmanager
def failing_as(kind: str) -> Iterator[None]:
    """Input errors raised inside carry ``kind`` (``failure_kind``; one that has a kind keeps it),
    so the action can say why a request failed; the error itself, its type and its words (the
    field and the fix), are unchanged for every other caller.

    >>> try:
    ...     with failing_as(GOAL_OUTSIDE_MAP):
    ...         raise InputError("goal_pose: 9 m from the nearest location")
    ... except InputError as exc:
    ...     print(kind_of(exc), exc)
    goal_outside_map goal_pose: 9 m from the nearest location
    """
    try:
        yield
    except InputError as exc:
        if not getattr(exc, "failure_kind", ""):
            exc.failure_kind = kind  # type: ignore[attr-defined]
        raise


def kind_of(exc: BaseException) -> str:
    """The failure kind of an exception a solve raised: its own, NO_MAP for a service not there
    yet, INVALID_REQUEST for other bad input, UNKNOWN for an internal error."""
    if getattr(exc, "failure_kind", ""):
        return str(exc.failure_kind)  # type: ignore[attr-defined]
    if isinstance(exc, ServiceUnavailable):
        return NO_MAP
    return INVALID_REQUEST if isinstance(exc, ExplainableNavError) else UNKNOWN


@dataclass(frozen=True)
class Outcome:
    """How a request ended: ``code`` (one of the codes above), its plan id, ``message`` (why it
    failed), ``kind`` (the failure's kind, see :func:`kind_of`) and on success the solved
    mission and its typed explanation as published."""

    code: str
    plan_id: int
    message: str = ""
    kind: str = ""
    solved: Any = None
    explanation: Any = None


class Requests(Generic[R]):
    """The latest request, the one being solved, and who waits for which; thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._plan_id = 0
        self._pending: R | None = None  # submitted, not yet taken by the solver
        self._pending_id: int | None = None
        self._unfinished: int | None = None  # the latest request's plan id until its solve ends
        self._waiting: dict[int, Callable[[Outcome], Any]] = {}
        self._progress: dict[int, Callable[[float, str], Any]] = {}
        self._cancelled: set[int] = set()
        self._claimed: set[int] = set()  # being published: no newer request or cancel ends its waiter
        self._closing = False

    @property
    def plan_id(self) -> int:
        """The latest plan id given out (0: none yet)."""
        with self._lock:
            return self._plan_id

    @property
    def busy(self) -> bool:
        """A request is pending or being solved."""
        with self._lock:
            return self._unfinished is not None

    def next_id(self) -> int:
        """A new plan id that supersedes whatever is being solved, with no request to solve
        (a patrol cleared: a solve still running must not be published)."""
        ended = []
        with self._lock:
            self._plan_id += 1
            self._pending, self._pending_id, self._unfinished = None, None, None
            ended = self._drop_waiting_below(self._plan_id)
            plan_id = self._plan_id
        self._call(ended, PREEMPTED, "a newer request replaced it")
        return plan_id

    def submit(self, make: Callable[[int, int | None], R], on_end: Callable[[Outcome], Any] | None = None,
               on_progress: Callable[[float, str], Any] | None = None) -> R:
        """``make(plan_id, supersedes)`` the next request (``supersedes``: the plan id it replaced
        before that one ended, or None) and make it the pending one; ``on_end`` gets its outcome,
        ``on_progress`` each stage of its solve."""
        with self._lock:
            superseded, self._plan_id = self._unfinished, self._plan_id + 1
            request = make(self._plan_id, superseded)
            self._pending, self._pending_id, self._unfinished = request, self._plan_id, self._plan_id
            ended = self._drop_waiting_below(self._plan_id)
            if on_end is not None:
                self._waiting[self._plan_id] = on_end
            if on_progress is not None:
                self._progress[self._plan_id] = on_progress
        self._call(ended, PREEMPTED, f"plan {self._plan_id} replaced it")
        return request

    def progress(self, plan_id: int, fraction: float, text: str) -> None:
        """A stage of ``plan_id``'s solve, for whoever asked to hear it."""
        with self._lock:
            on_progress = self._progress.get(plan_id) if plan_id in self._waiting else None
        if on_progress is not None:
            on_progress(fraction, text)

    def take(self) -> R | None:
        """The pending request for the solver (None: nothing new)."""
        with self._lock:
            request, self._pending, self._pending_id = self._pending, None, None
            return request

    def peek(self) -> R | None:
        """The pending request, left for the solver."""
        with self._lock:
            return self._pending

    def pending(self) -> bool:
        with self._lock:
            return self._pending_id is not None

    def current(self, plan_id: int) -> bool:
        """``plan_id`` is still the latest, not cancelled, and the node is not closing."""
        with self._lock:
            return self._plan_id == plan_id and plan_id not in self._cancelled and not self._closing

    def stopped(self, plan_id: int) -> bool:
        return not self.current(plan_id)

    def claim(self, plan_id: int) -> bool:
        """The solver is about to publish ``plan_id``'s plan: True if it still is the latest (then
        its waiter is kept for :meth:`finish` and hears the outcome of the publish), False if it was
        stopped meanwhile (publish nothing). One step under the lock: a newer request that came
        between a check and the publish would tell the waiter PREEMPTED while its plan went out."""
        with self._lock:
            if self._plan_id != plan_id or plan_id in self._cancelled or self._closing:
                return False
            self._claimed.add(plan_id)
            return True

    def cancel(self, plan_id: int) -> bool:
        """Stop ``plan_id`` (its solve stops at its next stage and publishes nothing); its waiter
        hears CANCELLED now. False if it had already ended."""
        with self._lock:
            if plan_id in self._claimed:  # its plan is going out: it ends DONE
                return False
            on_end = self._waiting.pop(plan_id, None)
            self._progress.pop(plan_id, None)
            if on_end is None:
                return False
            self._cancelled.add(plan_id)
            if self._pending_id == plan_id:  # not taken yet: nothing to stop
                self._pending, self._pending_id, self._unfinished = None, None, None
                self._cancelled.discard(plan_id)
        on_end(Outcome(CANCELLED, plan_id, "cancelled by the caller"))
        return True

    def finish(self, plan_id: int, outcome: Outcome) -> None:
        """The solver is done with ``plan_id``: its waiter (if still waiting) hears ``outcome``."""
        with self._lock:
            if self._unfinished == plan_id:
                self._unfinished = None
            on_end = self._waiting.pop(plan_id, None)
            self._progress.pop(plan_id, None)
            self._cancelled.discard(plan_id)
            self._claimed.discard(plan_id)
        if on_end is not None:
            on_end(outcome)

    def close(self) -> None:
        """The node stops: a running solve stops at its next stage; every waiter hears CLOSED."""
        with self._lock:
            self._closing = True
            ended = list(self._waiting.items())
            self._waiting.clear()
            self._progress.clear()
        self._call(ended, CLOSED, "the planner is shutting down")

    # --- caller holds the lock ---------------------------------------------------------------
    def _drop_waiting_below(self, plan_id: int) -> list[tuple[int, Callable[[Outcome], Any]]]:
        ended = [(i, cb) for i, cb in self._waiting.items() if i < plan_id and i not in self._claimed]
        for i, _ in ended:
            del self._waiting[i]
            self._progress.pop(i, None)
        return ended

    @staticmethod
    def _call(ended: list[tuple[int, Callable[[Outcome], Any]]], code: str, message: str) -> None:
        for plan_id, on_end in ended:
            on_end(Outcome(code, plan_id, message))
