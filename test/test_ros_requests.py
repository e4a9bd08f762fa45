"""The planner's request lifecycle (explainable_nav.ros.requests), without DDS: supersede,
cancel, finish and close each end a waiter exactly once, and a solve asks whether it must stop."""

from __future__ import annotations

import threading

import pytest

from explainable_nav.errors import InputError, ServiceUnavailable
from explainable_nav.ros import requests as rq
from explainable_nav.ros.requests import Outcome, Requests, failing_as, kind_of


def make(plan_id, supersedes):
    return {"plan_id": plan_id, "supersedes": supersedes}


def test_a_newer_request_preempts_the_older_and_each_waiter_hears_once():
    q: Requests = Requests()
    heard: dict[int, list[str]] = {1: [], 2: [], 3: []}
    for i in (1, 2, 3):
        q.submit(make, on_end=lambda o, i=i: heard[i].append((o.code, o.plan_id)))
    assert heard[1] == [(rq.PREEMPTED, 1)] and heard[2] == [(rq.PREEMPTED, 2)] and heard[3] == []
    taken = q.take()
    assert taken == {"plan_id": 3, "supersedes": 2} and q.take() is None
    assert q.stopped(1) and q.stopped(2) and q.current(3)
    q.finish(3, Outcome(rq.DONE, 3))
    q.finish(3, Outcome(rq.DONE, 3))  # a second finish reaches nobody
    assert heard[3] == [(rq.DONE, 3)] and not q.busy


def test_cancel_stops_the_running_solve_and_the_pending_one():
    q: Requests = Requests()
    heard = []
    q.submit(make, on_end=heard.append)
    q.take()  # being solved
    assert q.cancel(1) and q.stopped(1) and q.busy  # the solver still has it until its next stage
    assert [o.code for o in heard] == [rq.CANCELLED]
    q.finish(1, Outcome(rq.PREEMPTED, 1))  # the solver saw the stop: nobody hears it again
    assert len(heard) == 1 and not q.busy and not q.cancel(1)
    q.submit(make, on_end=heard.append)  # pending, never taken
    assert q.cancel(2) and q.take() is None and not q.busy
    assert [o.code for o in heard] == [rq.CANCELLED, rq.CANCELLED]


def test_a_request_nobody_waits_for_and_next_id_without_a_request():
    q: Requests = Requests()
    q.submit(make)
    assert not q.cancel(1)  # nobody waits: nothing to cancel by the action
    heard = []
    q.submit(make, on_end=heard.append)
    assert q.next_id() == 3 and [o.code for o in heard] == [rq.PREEMPTED]
    assert q.take() is None and not q.busy and q.plan_id == 3


def test_progress_reaches_only_the_waiting_request_and_close_ends_every_waiter():
    q: Requests = Requests()
    seen, heard = [], []
    q.submit(make, on_end=heard.append, on_progress=lambda f, t: seen.append((1, f, t)))
    q.progress(1, 0.5, "solving")
    q.submit(make, on_end=heard.append, on_progress=lambda f, t: seen.append((2, f, t)))
    q.progress(1, 0.6, "late")  # preempted: nobody hears it
    q.progress(2, 0.1, "building")
    assert seen == [(1, 0.5, "solving"), (2, 0.1, "building")]
    q.close()
    assert [(o.code, o.plan_id) for o in heard] == [(rq.PREEMPTED, 1), (rq.CLOSED, 2)]
    assert q.stopped(2)


def test_submits_from_many_threads_give_distinct_ids_and_one_survivor():
    q: Requests = Requests()
    outcomes = []
    lock = threading.Lock()

    def end(o):
        with lock:
            outcomes.append(o)

    threads = [threading.Thread(target=lambda: [q.submit(make, on_end=end) for _ in range(25)]) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert q.plan_id == 100
    assert sorted(o.plan_id for o in outcomes) == list(range(1, 100))  # all but the latest preempted
    assert all(o.code == rq.PREEMPTED for o in outcomes) and q.take()["plan_id"] == 100


def test_failure_kinds():
    with pytest.raises(InputError) as info:
        with failing_as(rq.NO_VALID_PATH):
            with failing_as(rq.GOAL_OUTSIDE_MAP):
                raise InputError("goal_pose: far")
    assert kind_of(info.value) == rq.GOAL_OUTSIDE_MAP  # the innermost kind wins
    assert kind_of(ServiceUnavailable("no map yet")) == rq.NO_MAP
    assert kind_of(InputError("frame")) == rq.INVALID_REQUEST
    assert kind_of(ZeroDivisionError()) == rq.UNKNOWN
    with pytest.raises(ZeroDivisionError):  # not input: not tagged, not swallowed
        with failing_as(rq.NO_VALID_PATH):
            raise ZeroDivisionError


def test_a_claimed_request_is_not_preempted_or_cancelled_while_its_plan_is_published():
    """The race a burst of goals hit: a newer goal came between the solver's "still current?" and
    its publish, so the older goal heard PREEMPTED while its plan went out. A claim is one step."""
    q: Requests = Requests()
    heard = []
    q.submit(make, on_end=heard.append)
    q.take()
    assert q.claim(1)  # the solver publishes plan 1 from here
    q.submit(make, on_end=heard.append)  # a newer goal meanwhile: plan 1's waiter keeps waiting
    assert not q.cancel(1) and heard == []
    q.finish(1, Outcome(rq.DONE, 1))
    assert [(o.code, o.plan_id) for o in heard] == [(rq.DONE, 1)]
    assert not q.claim(1)  # superseded before its claim: nothing to publish
    q.take()
    assert q.cancel(2) and not q.claim(2)  # cancelled before its claim: nothing to publish either
    assert [(o.code, o.plan_id) for o in heard] == [(rq.DONE, 1), (rq.CANCELLED, 2)]
