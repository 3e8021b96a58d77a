"""What every managed (lifecycle) vizloc node shares: autostart, guarded transitions, exit on shutdown.

nav2_amcl is a lifecycle node: Nav2's lifecycle manager configures and activates it, and deactivating
it stops its output without ending it. :class:`ManagedNode` gives the localizers and the beacon detector
the same behaviour around rclpy's :class:`~rclpy.lifecycle.LifecycleNode`:

- ``autostart`` (default true, read-only): :meth:`ManagedNode.start` configures and activates at
  start-up, so ``ros2 run`` alone brings a node up; false: it waits, unconfigured, for
  ``/<node>/change_state``;
- a transition the current state does not have is refused (``success: false``) and the node goes on
  (rclpy 7.1's own change_state service raises on a transition id the state lacks, which ends the
  executor's spin);
- :meth:`ManagedNode.transition` runs a transition's work: a VizlocError fails it (logged, the state
  stays), any other error is logged with its traceback and ends in rclpy's error processing;
- ``shutdown`` ends the process: the context shuts down at the subclass's next timer tick
  (:meth:`ManagedNode.exit_if_requested`), after the service's answer went out.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import rclpy
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.params import param
from vizloc_msgs_py.ros.node import declare_params

__all__ = ["FAILURE", "SUCCESS", "LifecycleParams", "ManagedNode"]

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE
_ERROR = TransitionCallbackReturn.ERROR


@dataclass(frozen=True)
class LifecycleParams:
    """How the managed node starts."""

    autostart: bool = param(
        True, "Configure and activate at start-up (false: wait unconfigured for a lifecycle manager)."
    )


class ManagedNode(LifecycleNode):
    """A lifecycle node with ``autostart``, refused invalid transitions and exit on shutdown.

    Subclasses create their entities in ``__init__`` (entities are not created while the events
    executor spins), call :meth:`start` last, wrap their configure work in :meth:`transition`, free
    what configure built in :meth:`free`, and call :meth:`exit_if_requested` from a timer.
    """

    def __init__(self, node_name: str, **node_options: Any) -> None:
        super().__init__(node_name, **node_options)
        self._refuse_invalid_transitions()
        self.lifecycle = declare_params(
            self, LifecycleParams, read_only={"autostart": "it acts at start-up only."}
        )
        #: The error of the last failed transition (raised by :meth:`start`).
        self.failure: BaseException | None = None
        self._exit_requested = False

    def start(self) -> None:
        """With ``autostart``, configure and activate now; the error of a failed transition is raised."""
        if not self.lifecycle.autostart:
            return
        for trigger in (self.trigger_configure, self.trigger_activate):
            if trigger() != SUCCESS:
                raise self.failure or VizlocError(f"{self.get_name()}: start-up transition failed")

    def _refuse_invalid_transitions(self) -> None:
        service = getattr(self, "_service_change_state", None)  # rclpy's, when it has the services
        if service is None:
            return
        answer = service.callback

        def guarded(request: Any, response: Any) -> Any:
            try:
                return answer(request, response)
            except _rclpy.RCLError:
                self.get_logger().warning(
                    f"transition {request.transition.label or request.transition.id} refused in state "
                    f"{self._state_machine.current_state[1]}"
                )
                response.success = False
                return response

        service.callback = guarded

    def transition(self, name: str, action: Callable[[], None]) -> TransitionCallbackReturn:
        """Run one transition's ``action`` (see the module docstring)."""
        try:
            action()
        except VizlocError as error:
            self.failure = error
            self.get_logger().error(f"{name} failed: {error}")
            return FAILURE
        except Exception as error:
            self.failure = error
            self.get_logger().error(f"{name} failed:\n{traceback.format_exc()}")
            return _ERROR
        return SUCCESS

    def free(self) -> None:
        """Free what configure built (the subclass's); called by cleanup, shutdown and error."""

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Free what configure built."""
        self.free()
        return super().on_cleanup(state)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Free it; the context shuts down at the next timer tick, after this answer went out."""
        self.free()
        self._exit_requested = True
        return super().on_shutdown(state)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """After a transition raised: free what configure built and go back to unconfigured."""
        self.free()
        return SUCCESS

    def exit_if_requested(self) -> bool:
        """Shut the node's context down if shutdown was asked for (True then): call it from a timer."""
        if not self._exit_requested:
            return False
        self._exit_requested = False
        rclpy.try_shutdown(context=self.context)
        return True
