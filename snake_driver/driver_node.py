# Copyright 2026 snake_robot contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
driver_node: joint_commands -> a serial servo controller; joint_states and diagnostics out.

Inputs: joint_commands (sensor_msgs/JointState, mapped by name). Outputs: joint_states
(sensor_msgs/JointState: the read-back positions where the protocol and the `readback`
parameter allow, else what was sent), diagnostics (diagnostic_msgs/DiagnosticArray: link up
or down, frame rate, bytes/s, errors, reconnects; on the absolute /diagnostics, as
diagnostic_aggregator expects) and actuation/timing (std_msgs/Float64MultiArray, latched:
[lead_s, frame_period_s] of snake_driver.actuation.ActuationTiming, from which gait_node
sends its commands ahead by the lead). A thin adapter around snake_driver.loop.DriverLoop,
where its rules live (joint_commands and their rejection, the watchdog, clamp warnings, the
stamp on the link's clock, the rate check, what joint_states and diagnostics carry, the ease
to neutral): callbacks here unpack messages into it, then publish and log what it returns.
All serial I/O happens on the link's own thread (snake_driver.link).

A lifecycle (managed) node: configure loads the calibration and opens the port (the
servos hold neutral), activate forwards joint_commands, deactivate eases to neutral and
ignores joint_commands, cleanup (and shutdown) applies on_shutdown and closes the port.
Without autostart (the default) a bare `ros2 run` waits unconfigured: the port stays closed
and nothing reaches the servos until `ros2 lifecycle set` configures and activates it. With
autostart:=true it configures and activates itself at start, so the servos follow
joint_commands at once; robot.launch.py and hil.launch.py start it that way (a transition
asked for from the launch process can be lost: ros2/rcl#1166). See docs/driver.md for
parameters, faults, the lifecycle and calibration.
"""

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.exceptions import ParameterException
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from snake_common.callback_guard import CallbackGuard
from snake_common.diagnostics import diagnostic_array
from snake_common.node_support import FieldParameters, guard_lifecycle_transitions
from snake_common.node_support import ParameterFlow, run_node
from snake_driver.actuation import actuation_timing
from snake_driver.link import ServoLink
from snake_driver.loop import driver_calibration, DriverLoop
from snake_driver.node_settings import DriverSettings
from std_msgs.msg import Float64MultiArray


class ConfigError(ValueError):
    """A configuration the driver refuses to start with; the message names the key."""


class DriverNode(LifecycleNode):
    """Drives the snake's servos through a serial servo controller (a lifecycle node)."""

    def __init__(self, **kwargs):
        """Declare parameters; with autostart configure and activate (ConfigError if bad)."""
        super().__init__('driver_node', **kwargs)
        guard_lifecycle_transitions(self)    # an invalid transition is refused, not fatal
        # The rules (snake_driver.loop.DriverLoop) with the link they own, from configure to
        # cleanup.
        self._loop: DriverLoop | None = None
        self._config_error = ''
        self._entities: list = []
        # Declared from the dataclass's field metadata (snake_common.fields); what the node
        # reads is the settings object built from them (ValueError names a bad field), which
        # follows every accepted set (ParameterFlow).
        self._fields = FieldParameters(self)
        try:
            self._fields.declare(DriverSettings)
            self._settings = self._settings_from()
        except (ValueError, ParameterException) as e:
            raise ConfigError(str(e)) from None
        ParameterFlow(self, self._fields, self._settings_from, self._apply_settings)
        if self._settings.autostart:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise ConfigError(self._config_error)
            self.trigger_activate()
        else:
            # The files are checked now, so a bad calibration is one fatal line at start, not
            # a failed configure later; the port stays closed.
            try:
                driver_calibration(self._settings)
            except (ValueError, ParameterException) as e:
                raise ConfigError(str(e)) from None
            name = self.get_fully_qualified_name()
            self.get_logger().info(
                f'unconfigured, port closed, servos untouched (autostart false): `ros2 '
                f'lifecycle set {name} configure`, then `activate`; or start it with '
                '-p autostart:=true')

    @property
    def _core(self) -> DriverLoop:
        # The loop from configure to cleanup. Every callback and transition that uses it
        # exists only in between: _teardown destroys them before it lets the loop go.
        if self._loop is None:
            raise RuntimeError('driver_node is not configured: no link')
        return self._loop

    @property
    def _link(self) -> ServoLink | None:
        """Return the link to the controller (None unless configured)."""
        return None if self._loop is None else self._loop.link

    # ---------------------------------------------------------------- lifecycle

    def on_configure(self, state):
        """Load and check the calibration, open the port (servos hold neutral)."""
        try:
            self._setup()
        except (ValueError, ParameterException) as e:
            self._config_error = str(e)
            self._teardown()
            if not self._settings.autostart:   # with autostart main() reports it (fatal)
                self.get_logger().error(f'configure failed, still unconfigured: {e}')
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        """Forward joint_commands to the servos from now on."""
        self._log(self._core.activate())
        return super().on_activate(state)

    def on_deactivate(self, state):
        """Ignore joint_commands and ease the servos to neutral at ease_speed_rad_s."""
        self._log(self._core.deactivate(self._now_s()))
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        """Apply on_shutdown (neutral or release) and close the port."""
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """Like cleanup, from any state."""
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        """Close the port; the node goes back to unconfigured."""
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def _make_loop(self, settings: DriverSettings) -> DriverLoop:
        # The protocol, the calibration and the loop around the link (ValueError naming the
        # file or key). A test may build it with a fake port or clock.
        protocol, cal, path = driver_calibration(settings)
        return DriverLoop(settings, protocol, cal, path)

    def _setup(self):
        loop = self._loop = self._make_loop(self._settings)
        self._log(loop.setup_log())
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        guard = self._guard = CallbackGuard(self.get_logger())   # no callback kills the node
        self._sub = self.create_subscription(JointState, 'joint_commands',
                                             guard.wrap(self._on_command, 'joint_commands'),
                                             reliable)
        self._pub_states = self.create_publisher(JointState, 'joint_states', 10)
        # Latched: a gait started later still learns how far ahead to send its commands.
        self._pub_timing = self.create_publisher(
            Float64MultiArray, 'actuation/timing',
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._pub_timing.publish(Float64MultiArray(
            data=list(actuation_timing(loop.link))))
        # Absolute, as diagnostic_aggregator expects (diagnostic_updater's topic).
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        settings = self._settings
        self._timer = self.create_timer(1.0 / settings.joint_states_rate_hz,
                                        guard.wrap(self._tick, 'tick'))
        self._diag_timer = self.create_timer(1.0 / settings.diagnostics_rate_hz,
                                             guard.wrap(self._diagnostics, 'diagnostics'))
        self._entities = [(self.destroy_subscription, self._sub),
                          (self.destroy_publisher, self._pub_states),
                          (self.destroy_publisher, self._pub_timing),
                          (self.destroy_publisher, self._pub_diag),
                          (self.destroy_timer, self._timer),
                          (self.destroy_timer, self._diag_timer)]
        loop.start(self._now_s())

    # ---------------------------------------------------------------- parameters

    def _settings_from(self, values=None) -> DriverSettings:
        # values: a candidate set ({parameter name: value}, ParameterFlow), else the
        # parameters as they are. The whole object is checked: ValueError names the field.
        return DriverSettings(**self._fields.values(DriverSettings, values))

    def _apply_settings(self, settings: DriverSettings, names: set[str]) -> None:
        self._settings = settings
        if self._loop is not None:
            self._loop.set_settings(settings)

    # ---------------------------------------------------------------- callbacks

    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    @staticmethod
    def _mono_s():
        # The link's clock (snake_driver.link: it paces a physical line).
        return time.monotonic()

    def _on_command(self, msg):
        stamp = msg.header.stamp
        self._log(self._core.command(msg.name, msg.position, msg.velocity, stamp.sec,
                                     stamp.nanosec, self._now_s(), self._mono_s()))

    def _tick(self):
        out = self._core.tick(self._now_s())
        self._log(out.log)
        if out.positions is not None:
            msg = JointState()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.name = list(self._core.names)
            msg.position = list(out.positions)
            self._pub_states.publish(msg)

    def _log(self, lines):
        # One call site per severity: rclpy refuses a call site that changes severity.
        log = self.get_logger()
        for level, text in lines:
            if level == 'info':
                log.info(text)
            elif level == 'warning':
                log.warning(text)
            else:
                log.error(text)

    def _diagnostics(self):
        loop = self._core
        level, message, values = loop.diagnostics(self._now_s())
        self._pub_diag.publish(diagnostic_array(
            self.get_clock().now().to_msg(), self.get_name(), 'servo link',
            f'{loop.protocol.name}@{loop.link.config.port}', level, message, values))

    # ---------------------------------------------------------------- shutdown

    def _teardown(self):
        """Ease to neutral (and stop the pulses if on_shutdown is release), close the port."""
        for destroy, entity in self._entities:
            destroy(entity)
        self._entities = []
        loop = self._loop
        if loop is not None:
            self._loop = None
            self._log(loop.shutdown())

    def destroy_node(self):
        """Ease to neutral (and stop the pulses if on_shutdown is release), then stop."""
        self._teardown()
        result = super().destroy_node()
        # rclpy's LifecycleNode leaves its rcl state machine (which holds the node handle)
        # to the garbage collector; collected in a process forked later, it segfaults there.
        machine = getattr(self, '_state_machine', None)
        if machine is not None:
            machine.destroy_when_not_in_use()
        return result


def main(args=None):
    """Run driver_node until Ctrl-C; exit 1 with one message on a bad configuration."""
    return run_node(DriverNode, 'driver_node', args, failure='bad configuration')


if __name__ == '__main__':
    sys.exit(main())
