"""Managed (lifecycle) nodes as Nav2's lifecycle manager drives them, for both of ours.

``configure`` reads the parameters and the map and creates the publishers; ``activate`` starts
serving (subscriptions, services, the action, timers); ``deactivate`` stops serving and keeps
every state (the last plan, the map, the latched outputs); ``cleanup`` and ``shutdown`` release
everything. A node made with ``autostart`` true (the default, what ``bringup`` and ``demo`` use)
walks configure and activate itself while it is built, and a bad configuration then raises, so
a console script says it in one line and exits 2; with ``autostart`` false it waits for
``change_state`` calls (``ros2 lifecycle set /planner configure``, or Nav2's lifecycle manager).

A subclass gives ``_configure``, ``_activate``, ``_deactivate`` (optional) and ``_cleanup``; an
exception refuses the transition with its reason in the log. Entities made in ``_activate``
through :meth:`ManagedNode.serve` are destroyed on deactivate.
"""

from __future__ import annotations

from typing import Any, TypeVar

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from explainable_nav.errors import InputError
from explainable_nav.ros.guard import failure_reason
from explainable_nav.ros.params import declare_row

E = TypeVar("E")
SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class ManagedNode(LifecycleNode):
    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        declare_row(self, name, "autostart")  # the table's row (ros/param_table.py), as every parameter
        self._served: list[Any] = []
        self._refusal: BaseException | None = None

    def autostart(self) -> None:
        """Walk configure and activate when ``autostart`` is set; raise the reason either fails."""
        if not self.get_parameter("autostart").value:
            self.get_logger().info("unconfigured: waiting for change_state (configure, then activate)")
            return
        for step, transition in (("configure", self.trigger_configure), ("activate", self.trigger_activate)):
            self._refusal = None
            if transition() != SUCCESS:
                if isinstance(self._refusal, Exception):
                    raise self._refusal
                raise InputError(f"{self.get_name()}: {step} failed; see the log above")

    def announce(self, line: str) -> None:
        """Log ``line`` (what the node serves) once, when the executor first runs it: a process
        whose other node refuses to start says only why, not what this one would have served."""
        def once() -> None:
            timer.cancel()
            self.get_logger().info(line)
        timer = self.serve(self.create_timer(0.0, once))

    def serve(self, entity: E) -> E:
        """``entity`` (made while activating) is destroyed on deactivate."""
        self._served.append(entity)
        return entity

    # --- rclpy's transition callbacks -----------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._step("configure", self._configure, undo=self._cleanup)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = self._step("activate", self._activate, undo=self._stop_serving)
        return super().on_activate(state) if result == SUCCESS else result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop_serving()
        self._deactivate()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._step("cleanup", self._cleanup)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop_serving()
        return self._step("shutdown", self._cleanup)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop_serving()
        return self._step("error processing", self._cleanup)

    # --- for the subclass -------------------------------------------------------------------------
    def _configure(self) -> None:
        raise NotImplementedError

    def _activate(self) -> None:
        raise NotImplementedError

    def _deactivate(self) -> None:
        """What else stops on deactivate (the served entities are gone already)."""

    def _cleanup(self) -> None:
        raise NotImplementedError

    # --- helpers ------------------------------------------------------------------------------------
    def _step(self, what: str, run: Any, undo: Any = None) -> TransitionCallbackReturn:
        try:
            run()
        except Exception as exc:  # noqa: BLE001 - a refused transition is a reason in the log, not an exit
            self._refusal = exc
            self.get_logger().error(f"{what} refused: {failure_reason(exc)}")
            if undo is not None:
                try:
                    undo()
                except Exception as cleanup_exc:  # noqa: BLE001 - the first reason is the one to tell
                    self.get_logger().debug(f"undoing {what}: {failure_reason(cleanup_exc)}")
            return FAILURE
        return SUCCESS

    def _stop_serving(self) -> None:
        served, self._served = self._served, []
        for entity in reversed(served):
            destroy(self, entity)


def destroy(node: Any, entity: Any) -> None:
    """Destroy one subscription, service, client, timer, guard condition, publisher or action server."""
    from rclpy.client import Client
    from rclpy.guard_condition import GuardCondition
    from rclpy.publisher import Publisher
    from rclpy.service import Service
    from rclpy.subscription import Subscription
    from rclpy.timer import Timer

    for kind, how in ((Subscription, node.destroy_subscription), (Service, node.destroy_service),
                      (Client, node.destroy_client), (Timer, node.destroy_timer),
                      (GuardCondition, node.destroy_guard_condition), (Publisher, node.destroy_publisher)):
        if isinstance(entity, kind):
            how(entity)
            return
    entity.destroy()  # an action server, or one of our classes that owns some
