"""How both nodes serve queries so that none starves and none blocks planning.

Two faults made concurrent calls fail, both seen in rclpy/rmw, not guessed:

* **Dropped requests.** A service created with rclpy's default QoS keeps the last 10
  requests (``rmw_qos_profile_services_default``: KEEP_LAST, depth 10). A burst of 20 arrives
  before the executor has taken the first; the reader history overwrites the oldest, so exactly
  10 were answered and 10 never, silently. :data:`SERVICE_QOS` keeps all (KEEP_ALL, reliable):
  DDS flow control holds the client back instead of dropping.
* **Deadlocked nested calls.** The explainer answers "why not" and CheckPreference by calling
  the planner; its callbacks were reentrant, so each concurrent call held one of the executor's
  4 threads while it waited, and the planner's *answer* needs a free thread to be taken from the
  client. A 4th concurrent call took the last thread: no answer could ever be taken until
  ``service_timeout``. Now each query service of a node runs in its own mutually exclusive
  :func:`query_group` (queries are queued and answered one at a time per service), so at most
  one thread per service waits, and :data:`EXECUTOR_THREADS` leaves threads for the answers,
  the subscriptions and the planner's solve.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from explainable_nav.errors import ServiceUnavailable

#: Requests (service side) and answers (client side) are queued, never overwritten.
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)

#: Threads of the executor that spins the nodes. In one process (bringup) at most two threads
#: wait on nested calls (the explainer's two query services), one computes the planner's
#: queries and one solves; the rest take answers, subscriptions, timers and parameters.
EXECUTOR_THREADS = 6

#: The longest wait for the planner's services to appear before a nested call is refused.
READY_TIMEOUT = 5.0


def query_group() -> MutuallyExclusiveCallbackGroup:
    """A callback group for one query service: its calls are queued and run one at a time."""
    return MutuallyExclusiveCallbackGroup()


def call(client: Any, request: Any, timeout: float) -> Any:
    """Call another node's service from inside a callback and wait for its answer in this thread.

    The answer is taken by another executor thread (the client must be in a reentrant group);
    no answer within ``timeout`` seconds is a :class:`ServiceUnavailable` naming the service.
    """
    # Poll: Client.wait_for_service() of the Jazzy wheels fails inside a callback (its context is None).
    deadline = time.monotonic() + min(READY_TIMEOUT, timeout)
    while not client.service_is_ready():
        if time.monotonic() > deadline:
            raise ServiceUnavailable(f"{client.srv_name}: the planner does not answer; is it running?")
        time.sleep(0.02)
    done = threading.Event()
    future = client.call_async(request)
    future.add_done_callback(lambda _: done.set())
    if not done.wait(timeout):
        client.remove_pending_request(future)
        raise ServiceUnavailable(f"{client.srv_name}: no answer within service_timeout = {timeout} s")
    return future.result()
