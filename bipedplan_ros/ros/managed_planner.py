# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``planner_node --managed``: the planner as a lifecycle (managed) node.

The same node as :class:`~.planner_node.PlannerNode`, driven through the standard
lifecycle services (``change_state``, ``get_state``, ... under the node's name), as Nav2's
lifecycle manager or a ros2_control-style bring-up drive theirs:

- **configure** declares and checks the parameters, makes the planner and the topics,
  services and parameter callbacks (nothing is published); bad parameters fail the
  transition and leave the node unconfigured, with the reason in the log;
- **activate** starts planning from ``com_state`` and publishing (references, markers,
  ``/diagnostics``);
- **deactivate** stops that, and clears the viewers with a ``plan_markers`` DELETEALL;
- **cleanup** destroys what configure made and undeclares the parameters;
- **shutdown** does what is needed of both from any state.

While unconfigured or inactive the node publishes nothing: states are ignored, and the
``replan`` service answers that the node is inactive.
"""

from __future__ import annotations

from typing import Any

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription

from .planner_node import PlannerNode
from ..exceptions import InvalidInput
from ..online.params import PARAMETER_INFO

__all__ = ['ManagedPlannerNode']


def _entities(node: Any) -> set[Any]:
    """The node's publishers, subscriptions and services (to tell configure's apart)."""
    return {*node.publishers, *node.subscriptions, *node.services}


class ManagedPlannerNode(PlannerNode, LifecycleNode):
    """The planner node, configured and activated through the lifecycle services."""

    def __init__(self, *, floor: bool = False, **kwargs: Any) -> None:
        LifecycleNode.__init__(self, 'planner_node', **kwargs)
        self._floor_option = floor
        self._active = False
        self._configured: set[Any] | None = None   # what configure made, once it has
        self.get_logger().info('managed: unconfigured, waiting for configure')

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Declare and check the parameters, make the planner and its interfaces."""
        before = _entities(self)
        try:
            self._configure(self._floor_option)
        except (InvalidInput, ValueError) as error:
            self.get_logger().error(f'configure failed: {error}')
            self._configured = _entities(self) - before
            self._release()
            return TransitionCallbackReturn.FAILURE
        self._configured = _entities(self) - before
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start planning and publishing."""
        self._activate()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop planning and publishing; clear the viewers' markers."""
        self._deactivate()
        self._output.publish_delete_all(self._now_ns())
        self.get_logger().info('deactivated: markers cleared, nothing published')
        return TransitionCallbackReturn.SUCCESS

    def _deactivate(self) -> None:
        """Stop planning and publishing (the timers go; states are ignored from now on)."""
        self._active = False
        for timer in self._timers:
            self.destroy_timer(timer)
        self._timers = []

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy what configure made; undeclare the parameters."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """From any state: stop (clearing the markers) and release what was made."""
        if self._active:
            self.on_deactivate(state)
        if self._configured is not None:
            self._release()
        return TransitionCallbackReturn.SUCCESS

    def _release(self) -> None:
        """Destroy configure's publishers, subscriptions and services.

        Remove its parameter callbacks and undeclare the planner parameters.
        """
        for entity in self._configured or ():
            if isinstance(entity, Publisher):
                self.destroy_publisher(entity)
            elif isinstance(entity, Subscription):
                self.destroy_subscription(entity)
            else:
                self.destroy_service(entity)
        self._configured = None
        for remove, callback in ((self.remove_on_set_parameters_callback,
                                  self._on_set_parameters),
                                 (self.remove_post_set_parameters_callback,
                                  self._after_set_parameters)):
            try:
                remove(callback)
            except ValueError:
                pass                      # configure failed before adding it
        for name in PARAMETER_INFO:       # (hardware_id is read-only: it stays)
            if self.has_parameter(name):
                self.undeclare_parameter(name)
