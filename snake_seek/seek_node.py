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
seek_node: the target's PointStamped -> gait/command, turning toward it and stopping near it.

A thin node around snake_seek.loop.SeekLoop, where its rules live (the loop steps
snake_seek.behaviour.SeekBehaviour at every tick of rate_hz); the in-process seek task drives
the same loop. It never drives on its own: it starts disabled and publishes nothing until
enabled by the std_srvs/SetBool service `seek/enable` (or the parameter `enabled`). While
enabled it publishes gait/command (sensor_msgs/JointState, names omega, alpha, gamma, as
teleop_node does) at rate_hz: toward the target while it is seen, stopped at
stop_distance_m, stopped when it is lost, then a slow search turn. Disabled again, it
publishes one stop and then nothing, so teleop_node can drive. The pad wins: a gait/command
from any other node (teleop_node while its deadman is held) disables the seek at once,
without a stop (yield_to_others; enable it again with the service). A target point older
than target_timeout_s (its stamp against this node's clock) counts as not seen, and so does
one with NaN or inf in it (a throttled warning says so). The state goes to seek/state
(std_msgs/String, latched) and /diagnostics. Parameters and tuning: docs/seek.md.
"""

import collections
import dataclasses

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from snake_common.callback_guard import CallbackGuard
from snake_common.diagnostics import diagnostic_array
from snake_common.node_support import FieldParameters, ParameterFlow, run_node
from snake_seek.behaviour import SeekParams
from snake_seek.loop import GAIT_NAMES, SeekLoop, SeekOutput
from snake_seek.node_settings import SeekNodeSettings
from std_msgs.msg import String
from std_srvs.srv import SetBool


class SeekNode(Node):
    """Drives gait/command from the target point with SeekLoop, once enabled."""

    def __init__(self, **kwargs):
        """Declare parameters, validate them (ValueError names the bad one), wire topics."""
        super().__init__('seek_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_common.fields).
        self._fields = FieldParameters(self)
        self._fields.declare(SeekParams)
        self._fields.declare(SeekNodeSettings)
        settings = SeekNodeSettings(**self._fields.values(SeekNodeSettings))
        # The rules (enabling, yielding, the target's age, the tick) are snake_seek.loop's.
        self._core = SeekLoop(SeekParams(**self._fields.values(SeekParams)), settings,
                              self.resolve_service_name('seek/enable'))
        # _own_key of our own gait/command: which messages on the topic are another node's
        # is a question about messages (our own come back to our subscription).
        self._sent: collections.deque[tuple] = collections.deque(maxlen=64)
        ParameterFlow(self, self._fields, self._check_settings, self._apply_parameters)

        guard = self._guard = CallbackGuard(self.get_logger())
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._pub_cmd = self.create_publisher(JointState, 'gait/command', reliable)
        self._pub_state = self.create_publisher(String, 'seek/state', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', reliable)
        self.create_subscription(JointState, 'gait/command',
                                 guard.wrap(self._on_gait_command, 'gait/command'), reliable)
        self.create_subscription(PointStamped, 'target', guard.wrap(self._on_target, 'target'),
                                 10)
        self.create_service(SetBool, 'seek/enable', guard.wrap(self._on_enable, 'seek/enable'))
        self._timer = self.create_timer(self._core.period_s, guard.wrap(self._tick, 'tick'))
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._diag_timer = self.create_timer(
            1.0 / settings.diagnostics_rate_hz,
            guard.wrap(self._publish_diagnostics, 'diagnostics'), clock=self._wall)
        self._handle(self._core.start(self._now_s()))
        p = self._core.params
        self.get_logger().info(
            f'seek_node: {"ENABLED" if self._core.enabled else "disabled"} (service '
            f'{self.resolve_service_name("seek/enable")}); stops at {p.stop_distance_m:g} m, '
            f'{self.resolve_topic_name("target")} -> {self.resolve_topic_name("gait/command")}')

    # -- parameters -------------------------------------------------------------------------

    def _check_settings(self, values):
        return (SeekParams(**self._fields.values(SeekParams, values)),
                SeekNodeSettings(**self._fields.values(SeekNodeSettings, values)))

    def _apply_parameters(self, built, names):
        params, settings = built
        if names & {f.name for f in dataclasses.fields(SeekParams)}:
            self._core.set_params(params)
        self._handle(self._core.set_settings(settings, self._now_s()))

    # -- callbacks --------------------------------------------------------------------------

    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_enable(self, request, response):
        was = self._core.enabled
        # Through the parameter, so `ros2 param get .. enabled` always tells the truth.
        result = self.set_parameters([Parameter('enabled', value=bool(request.data))])[0]
        response.success = result.successful
        if not result.successful:
            response.message = result.reason
            return response
        now = 'enabled' if self._core.enabled else 'disabled'
        again = ' (it already was)' if was == self._core.enabled else ''
        response.message = f'seek {now}{again}'
        return response

    def _on_target(self, msg):
        stamp = msg.header.stamp
        self._handle(self._core.target(msg.point.x, msg.point.y, msg.point.z, stamp.sec,
                                       stamp.nanosec, self._now_s()))

    @staticmethod
    def _own_key(msg):
        # Stamp and values: on a coarse /clock teleop_node's stamps can equal ours, and a
        # command equal to ours in both is no fight.
        return (msg.header.stamp.sec, msg.header.stamp.nanosec, tuple(msg.name),
                tuple(msg.position))

    def _on_gait_command(self, msg):
        if self._own_key(msg) in self._sent:
            return
        self._handle(self._core.other_command(self._now_s()))
        if self._core.enabled != self.get_parameter('enabled').value:
            # Disabled by the loop: the parameter follows (applying it again changes nothing).
            self.set_parameters([Parameter('enabled', value=self._core.enabled)])

    def _tick(self):
        self._handle(self._core.tick(self._now_s()))

    # -- outputs ----------------------------------------------------------------------------

    def _handle(self, out: SeekOutput):
        logger = self.get_logger()
        for level, text in out.log:
            if level == 'info':      # rclpy wants one severity per call site
                logger.info(text)
            else:
                logger.warning(text)
        if out.command is not None:
            cmd = out.command
            self._publish_command(cmd.omega, cmd.alpha, cmd.gamma)
        if out.state is not None:
            self._pub_state.publish(String(data=out.state))

    def _publish_command(self, omega, alpha, gamma):
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = list(GAIT_NAMES)
        msg.position = [float(omega), float(alpha), float(gamma)]
        self._sent.append(self._own_key(msg))
        self._pub_cmd.publish(msg)

    def _publish_diagnostics(self):
        message, values = self._core.diagnostics(self._now_s())
        self._pub_diag.publish(diagnostic_array(
            self.get_clock().now().to_msg(), self.get_name(), 'seek', 'seek', 'ok', message,
            values))


def main(args=None):
    """Run seek_node until Ctrl-C or shutdown; returns 1 on a bad parameter."""
    return run_node(SeekNode, 'seek_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
