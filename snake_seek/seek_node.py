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

A thin node around snake_seek.behaviour.SeekBehaviour. It never drives on its own: it starts
disabled and publishes nothing until enabled by the std_srvs/SetBool service `seek/enable`
(or the parameter `enabled`). While enabled it publishes gait/command (sensor_msgs/JointState,
names omega, alpha, gamma, as teleop_node does) at rate_hz: toward the target while it is
seen, stopped at stop_distance_m, stopped when it is lost, then a slow search turn. Disabled
again, it publishes one stop and then nothing, so teleop_node can drive. The pad wins: a
gait/command from any other node (teleop_node while its deadman is held) disables the seek
at once, without a stop (yield_to_others; enable it again with the service). A target point
older than target_timeout_s (its stamp against this node's clock) counts as not seen, and
so does one with NaN or inf in it (a throttled warning says so). The state goes to
seek/state (std_msgs/String, latched) and /diagnostics. Parameters and tuning: docs/seek.md.
"""

import collections
import dataclasses
import math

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
from snake_seek.behaviour import SeekBehaviour, SeekParams
from snake_seek.detector import Detection
from snake_seek.node_settings import SeekNodeSettings
from std_msgs.msg import String
from std_srvs.srv import SetBool

WARN_THROTTLE_S = 2.0
GAIT_NAMES = ('omega', 'alpha', 'gamma')


def point_detection(x, y, z, age_s, timeout_s):
    """
    Return the Detection of a target point (optical frame, m) of age age_s, or a reason.

    A str says why the point counts as not seen: not finite, zero, or older than timeout_s
    (or stamped more than timeout_s in the future).
    """
    if not all(math.isfinite(v) for v in (x, y, z)):
        return f'target point ({x}, {y}, {z}) is not finite: counted as not seen'
    if not -timeout_s <= age_s <= timeout_s:
        return (f'target point is {age_s:.3f} s old (target_timeout_s {timeout_s:g}): counted '
                'as not seen')
    try:
        return Detection.from_point_optical((x, y, z))
    except ValueError as e:
        return f'target {e}: counted as not seen'


class SeekNode(Node):
    """Drives gait/command from the target point with SeekBehaviour, once enabled."""

    def __init__(self, **kwargs):
        """Declare parameters, validate them (ValueError names the bad one), wire topics."""
        super().__init__('seek_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_common.fields).
        self._fields = FieldParameters(self)
        self._fields.declare(SeekParams)
        self._fields.declare(SeekNodeSettings)
        self._core = SeekBehaviour(self._seek_params({}))
        self._settings = SeekNodeSettings(**self._fields.values(SeekNodeSettings))
        self._pending = None          # the newest target since the last tick
        self._last_point_s = None     # node-clock arrival of the last good point
        self._last_cmd = None
        self._stop_due = False
        self._state = None
        # _own_key of our own gait/command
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
        self._timer = self.create_timer(1.0 / self._settings.rate_hz,
                                        guard.wrap(self._tick, 'tick'))
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._diag_timer = self.create_timer(
            1.0 / self._settings.diagnostics_rate_hz,
            guard.wrap(self._publish_diagnostics, 'diagnostics'), clock=self._wall)
        if self._settings.enabled:
            self._core.enable(self._now_s())
        self._publish_state()
        p = self._core.params
        self.get_logger().info(
            f'seek_node: {"ENABLED" if self._core.enabled else "disabled"} (service '
            f'{self.resolve_service_name("seek/enable")}); stops at {p.stop_distance_m:g} m, '
            f'{self.resolve_topic_name("target")} -> {self.resolve_topic_name("gait/command")}')

    # -- parameters -------------------------------------------------------------------------

    def _seek_params(self, changes):
        values = self._fields.values(SeekParams)
        values.update({k: v for k, v in changes.items() if k in values})
        return SeekParams(**values)

    def _check_settings(self, values):
        return (SeekParams(**self._fields.values(SeekParams, values)),
                SeekNodeSettings(**self._fields.values(SeekNodeSettings, values)))

    def _apply_parameters(self, built, names):
        params, settings = built
        if names & {f.name for f in dataclasses.fields(SeekParams)}:
            self._core.set_params(params)
        self._settings = settings
        if 'enabled' in names:
            self._set_enabled(self._settings.enabled)

    def _set_enabled(self, enabled):
        if enabled == self._core.enabled:
            return
        if enabled:
            self._core.enable(self._now_s())
            self._pending = None
            self.get_logger().info('seek enabled: seek_node drives gait/command')
        else:
            self._core.disable()
            self._stop_due = True
            self.get_logger().info('seek disabled: one stop sent, gait/command left to others')
        self._publish_state()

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
        if not self._core.enabled:
            return      # nothing to steer; nor a warning about a target nobody uses
        stamp = msg.header.stamp
        now_s = self._now_s()
        # An unstamped point (stamp 0) is taken as new on arrival.
        age = 0.0 if stamp.sec == 0 and stamp.nanosec == 0 else (
            now_s - (stamp.sec + stamp.nanosec * 1e-9))
        got = point_detection(msg.point.x, msg.point.y, msg.point.z, age,
                              self._settings.target_timeout_s)
        if isinstance(got, str):
            if 'finite' in got or 'zero' in got:
                self.get_logger().warning(got, throttle_duration_sec=WARN_THROTTLE_S)
            else:
                self.get_logger().warning(got + ' (is the camera clock that of this node?)',
                                          throttle_duration_sec=WARN_THROTTLE_S)
            return
        self._pending = got
        self._last_point_s = now_s

    @staticmethod
    def _own_key(msg):
        # Stamp and values: on a coarse /clock teleop_node's stamps can equal ours, and a
        # command equal to ours in both is no fight.
        return (msg.header.stamp.sec, msg.header.stamp.nanosec, tuple(msg.name),
                tuple(msg.position))

    def _on_gait_command(self, msg):
        if not self._core.enabled or self._own_key(msg) in self._sent:
            return
        if not self._settings.yield_to_others:
            return
        self.get_logger().warning(
            "another node sent gait/command (teleop's deadman?): seek disabled, the other "
            f'node drives; enable again with {self.resolve_service_name("seek/enable")}')
        self.set_parameters([Parameter('enabled', value=False)])
        self._stop_due = False     # the other node is driving: no stop from us

    def _tick(self):
        if self._stop_due:
            self._stop_due = False
            p = self._core.params
            self._publish_command(0.0, p.approach_alpha_rad, 0.0)
        if not self._core.enabled:
            return
        detection, self._pending = self._pending, None
        cmd = self._core.step(self._now_s(), detection)
        self._last_cmd = cmd
        self._publish_command(cmd.omega, cmd.alpha, cmd.gamma)
        if cmd.state != self._state:
            self._publish_state()

    def _publish_command(self, omega, alpha, gamma):
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = list(GAIT_NAMES)
        msg.position = [float(omega), float(alpha), float(gamma)]
        self._sent.append(self._own_key(msg))
        self._pub_cmd.publish(msg)

    def _publish_state(self):
        self._state = self._core.state
        self._pub_state.publish(String(data=self._state))

    def _publish_diagnostics(self):
        cmd = self._last_cmd
        age = None if self._last_point_s is None else self._now_s() - self._last_point_s
        values = {
            'enabled': str(self._core.enabled).lower(), 'state': self._core.state,
            'target_age_s': 'none' if age is None else f'{age:.2f}',
            'bearing_deg': ('none' if cmd is None or not math.isfinite(cmd.bearing_rad)
                            else f'{math.degrees(cmd.bearing_rad):.1f}'),
            'distance_m': ('none' if cmd is None or not math.isfinite(cmd.distance_m)
                           else f'{cmd.distance_m:.2f}'),
        }
        if cmd is not None and self._core.enabled:
            values.update(omega=f'{cmd.omega:.3f}', gamma=f'{cmd.gamma:.3f}')
        self._pub_diag.publish(diagnostic_array(
            self.get_clock().now().to_msg(), self.get_name(), 'seek', 'seek', 'ok',
            self._core.state, values))


def main(args=None):
    """Run seek_node until Ctrl-C or shutdown; returns 1 on a bad parameter."""
    return run_node(SeekNode, 'seek_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
