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
gait_node: publishes joint targets for every joint at a fixed rate on the node clock.

Inputs: gait/command (sensor_msgs/JointState, named omega/alpha/gamma), cmd_vel
(geometry_msgs/Twist), head/imu (sensor_msgs/Imu, for the feedback correction) and every
gait setting as a parameter. Outputs: joint_commands and gait/state (sensor_msgs/JointState);
for ros2_control, optionally (off by default) std_msgs/Float64MultiArray on
forward_command_topic (positions) and forward_velocity_topic (velocities) and
trajectory_msgs/JointTrajectory on trajectory_topic, in the joint order of controller_joints
(docs/gait.md, "ros2_control"). With controller_manager set it asks that controller_manager
whether forward_command_topic's controller is active; while it is not (a posture move of
another controller), the forward topics are silent and the gait resumes from joint_states at
the servo speed (docs/ros2_control.md). The logic is in
snake_gait.generator and snake_gait.commands; this node only wires it up.
"""

import dataclasses
import math
import time

from geometry_msgs.msg import Twist
import numpy as np
from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from snake_gait import generator as gen_mod
from snake_gait import quaternion
from snake_gait.callback_guard import CallbackGuard
from snake_gait.commands import CommandWatchdog, default_cmd_vel_gains
from snake_gait.commands import parse_gait_command, twist_to_command
from snake_gait.corrections import HeadSensors
from snake_gait.fields import aliases
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.node_support import FieldParameters, run_node
from snake_gait.params import GaitParams
from snake_gait.ros2_control import controller_order, reorder
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

STATE_NAMES = ('omega', 'alpha', 'gamma', 'phase', 'correction', 'correction_g',
               'correction_h', 'caterpillar_weight')
_FLAG_TEXT = {
    gen_mod.CORRECTION_SCALED: 'head correction scaled down (g = {g:.3f}) to keep joint 1 '
                               'within +-{lim:.3f} rad',
    gen_mod.GAMMA_CLAMPED: 'gamma target {gt:.3f} rad reduced so that alpha + |gamma| stays '
                           'within +-{lim:.3f} rad',
    gen_mod.SLEW_LIMITED: 'a joint target was held to servo_max_speed_rad_s = {v:.2f} rad/s',
    gen_mod.JOINT_CLAMPED: 'a joint target was clamped to +-{lim:.3f} rad',
}

CONTROLLER_POLL_S = 0.2     # controller_manager set: list_controllers every this, s (wall)
CONTROLLER_ANSWER_S = 2.0   # a list_controllers call unanswered this long is sent again, s
IMU_QUEUE_MAX = 256         # head/imu samples kept between two ticks (the oldest are dropped)
_GAIT_FIELDS = {f.name for f in dataclasses.fields(GaitParams)}
# Every name a gait parameter answers to, the old (deprecated) ones too.
_GAIT_NAMES = _GAIT_FIELDS | set(aliases(GaitParams))


def _head_correction_false_is_off(params):
    # `ros2 param set ... head_correction off` sends YAML false: store it as the mode 'off'.
    return [Parameter('head_correction', value='off')
            if p.name == 'head_correction' and p.value is False else p for p in params]


class GaitNode(Node):
    """Turns omega, alpha, gamma and the gait parameters into joint_commands."""

    def __init__(self, **kwargs):
        super().__init__('gait_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_gait.fields), old names too.
        self._fields = FieldParameters(self)
        # Dynamic typing: a bare `head_correction:=off` arrives as YAML false.
        self._fields.declare(GaitParams, dynamic_typing=('head_correction',))
        self._fields.declare(GaitNodeSettings, skip=('controller_joints',))
        if self.get_parameter('head_correction').value is False:
            self.set_parameters([Parameter('head_correction', value='off')])
        # Raises ValueError (naming the field) for an invalid combination at start-up.
        self._params = self._gait_params_from({})
        self._gen = gen_mod.GaitGenerator(self._params)
        self._settings = GaitNodeSettings(**self._fields.values(GaitNodeSettings))
        self._watchdog = CommandWatchdog(self.get_parameter('command_timeout_s').value)
        self._read_cmd_vel_gains()
        self._imu_timeout = self.get_parameter('imu_timeout_s').value
        self._imu_latency = self.get_parameter('imu_latency_s').value
        self._imu_queue = []        # (sample time on the node clock, yaw or None, rate)
        self._event_logged = {}
        self._last_tick = None
        self.add_pre_set_parameters_callback(
            lambda params: _head_correction_false_is_off(self._fields.pre_set(params)))
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._pub_cmd = self.create_publisher(JointState, 'joint_commands', reliable)
        self._pub_state = self.create_publisher(JointState, 'gait/state', reliable)
        guard = self._guard = CallbackGuard(self.get_logger())   # no callback kills the node
        self.create_subscription(JointState, 'gait/command',
                                 guard.wrap(self._on_gait_command, 'gait/command'), reliable)
        self.create_subscription(Twist, 'cmd_vel', guard.wrap(self._on_cmd_vel, 'cmd_vel'),
                                 reliable)
        self.create_subscription(Imu, 'head/imu', guard.wrap(self._on_imu, 'head/imu'),
                                 qos_profile_sensor_data)
        self._tick_guarded = guard.wrap(self._tick, 'tick')
        self._timer = self.create_timer(1.0 / self.get_parameter('rate_hz').value,
                                        self._tick_guarded)
        self._init_ros2_control()
        self._init_controller_watch()
        self.get_logger().info(
            f'gait_node: {self._params.n_segments} segments, {len(self._gen.names)} joints at '
            f'{self.get_parameter("rate_hz").value:g} Hz, gait {self._params.gait}, head '
            f'correction {self._params.head_correction}')

    # Parameters -------------------------------------------------------------------------
    def _read_cmd_vel_gains(self):
        n = self.get_parameter('n_segments').value
        derived = default_cmd_vel_gains(n, self.get_parameter('spacing_m').value)
        self._omega_gain = self.get_parameter('cmd_vel_omega_gain').value or derived[0]
        self._gamma_gain = self.get_parameter('cmd_vel_gamma_gain').value or derived[1]

    def _gait_params_from(self, changes):
        values = self._fields.values(GaitParams)
        values.update({k: v for k, v in changes.items() if k in _GAIT_FIELDS})
        return GaitParams(**values)

    def _settings_from(self, changes):
        values = self._fields.values(GaitNodeSettings)
        values.update({k: v for k, v in changes.items() if k in values})
        return GaitNodeSettings(**values)

    def _validate_parameters(self, params):
        changes = {p.name: p.value for p in params}
        for p in params:
            if p.type_ == ParameterType.PARAMETER_NOT_SET:
                return SetParametersResult(successful=False,
                                           reason=f'{p.name} cannot be unset')
        try:
            self._gait_params_from(changes)
            self._settings_from(changes)
            if 'controller_joints' in changes:
                controller_order(changes['controller_joints'], self._gen.names)
        except (TypeError, ValueError) as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params):
        names = {p.name for p in params}
        if names & _GAIT_NAMES:
            self._params = self._gait_params_from({})
            self._gen.set_params(self._params)
        if 'command_timeout_s' in names:
            self._watchdog.timeout_s = self.get_parameter('command_timeout_s').value
        self._read_cmd_vel_gains()
        self._imu_timeout = self.get_parameter('imu_timeout_s').value
        self._imu_latency = self.get_parameter('imu_latency_s').value
        if names & {'forward_command_topic', 'forward_velocity_topic', 'trajectory_topic',
                    'controller_joints'}:
            self._make_ros2_control_publishers()
        if 'rate_hz' in names:
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / self.get_parameter('rate_hz').value,
                                            self._tick_guarded)

    # Inputs -----------------------------------------------------------------------------
    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _apply_command(self, parsed, topic):
        if parsed.error:
            self.get_logger().warning(parsed.error, throttle_duration_sec=2.0)
            return
        if parsed.unknown:
            self.get_logger().warning(
                f'{topic}: unknown names {list(parsed.unknown)} ignored (known: omega, alpha, '
                'gamma)', throttle_duration_sec=2.0)
        if parsed.values:
            self._gen.command(**parsed.values)
            self._watchdog.feed(self._now_s())

    def _on_gait_command(self, msg):
        self._apply_command(parse_gait_command(msg.name, msg.position), 'gait/command')

    def _on_cmd_vel(self, msg):
        self._apply_command(twist_to_command(msg.linear.x, msg.angular.z, self._omega_gain,
                                             self._gamma_gain), 'cmd_vel')

    def _on_imu(self, msg):
        now_s = self._now_s()
        sample = imu_sample(msg, now_s, self._imu_timeout or 1.0, self._imu_latency)
        if isinstance(sample, str):
            # One throttle per kind of problem (field and reason), not per value.
            kind = 'imu ' + sample.split(' ', 1)[0] + sample.rsplit(' ', 2)[-1]
            self._warn_once_in(f'head/imu ignored: {sample}', kind, 2.0)
            return
        if len(self._imu_queue) >= IMU_QUEUE_MAX:
            del self._imu_queue[0]
        self._imu_queue.append(sample)

    def _warn_once_in(self, text, key, period_s, level='warning'):
        # One warning per key and period: the generator's events and the IMU's problems come
        # from one call site each, so rclpy's per-site throttle would hide all but one kind.
        now = self._now_s()
        last = self._event_logged.get(key)
        if last is not None and 0.0 <= now - last < period_s:
            return
        self._event_logged[key] = now
        if level == 'info':      # rclpy wants one severity per call site
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)

    # Output -----------------------------------------------------------------------------
    def _tick(self):
        now = self.get_clock().now()
        now_s = now.nanoseconds * 1e-9
        period = 1.0 / self.get_parameter('rate_hz').value
        # dt from integer nanoseconds: seconds since 1970 as a float lose 0.2 us, enough
        # for a slew-limited step to exceed servo_max_speed_rad_s * (stamp difference).
        if self._last_tick is None or now.nanoseconds < self._last_tick:
            dt = period if self._last_tick is None else 0.0
        else:
            dt = (now.nanoseconds - self._last_tick) * 1e-9
        self._last_tick = now.nanoseconds
        if self._watchdog.expired(now_s):
            self.get_logger().warning(
                f'no gait/command or cmd_vel for {self._watchdog.timeout_s:g} s: stopping '
                '(omega -> 0)')
            self._gen.command(omega=0.0)
        if self._resume_pending and self._joints_now is not None:
            # Not followed (another controller moves the joints), or the first tick after:
            # start from where the joints are, reached the gait's pose at the servo speed.
            self._gen.resume_from(self._joints_now)
            self._resume_pending = not self._ctrl_active
        queue, self._imu_queue = self._imu_queue, []
        samples = tuple(HeadSensors(yaw, rate, max(0.0, now_s - t)) for t, yaw, rate in queue)
        out = self._gen.step(dt, samples or None)
        for level, text in out.events:
            # Estimates, fallbacks and state changes are rare: all logged; repeated problems
            # (a bad sample) at most every 5 s per kind.
            self._warn_once_in(text, text[:32] if level == 'warning' else text, 5.0, level)
        for flag in out.flags:
            text = _FLAG_TEXT[flag].format(g=out.correction_g, lim=self._params.joint_limit_rad,
                                           gt=self._gen.targets['gamma'],
                                           v=self._params.servo_max_speed_rad_s)
            self.get_logger().warning(text, throttle_duration_sec=5.0)

        msg = JointState()
        msg.header.stamp = now.to_msg()
        msg.name = list(out.names)
        msg.position = out.positions.tolist()
        msg.velocity = out.velocities.tolist()
        self._pub_cmd.publish(msg)

        state = JointState()
        state.header.stamp = msg.header.stamp
        state.name = list(STATE_NAMES)
        state.position = [out.omega, out.alpha, out.gamma, out.phase, out.correction,
                          out.correction_g, out.correction_h, out.caterpillar_weight]
        self._pub_state.publish(state)
        self._publish_ros2_control(msg)

    # ros2_control outputs (off by default) ------------------------------------------------
    def _init_ros2_control(self):
        names = list(self._gen.names)
        self._ctrl_pubs = {}
        self._ctrl_order = list(range(len(names)))
        self._fields.declare(GaitNodeSettings, only=('controller_joints',),
                             values={'controller_joints': names})
        self._make_ros2_control_publishers()

    def _make_ros2_control_publishers(self):
        # Raises ValueError (naming controller_joints) at start-up; live changes were
        # checked by _validate_parameters.
        self._ctrl_order = controller_order(self.get_parameter('controller_joints').value,
                                            self._gen.names)
        for pub in self._ctrl_pubs.values():
            self.destroy_publisher(pub)
        self._ctrl_pubs = {}
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        for key, msg_type in (('forward_command_topic', Float64MultiArray),
                              ('forward_velocity_topic', Float64MultiArray),
                              ('trajectory_topic', JointTrajectory)):
            topic = self.get_parameter(key).value.strip()
            if topic:
                self._ctrl_pubs[key] = self.create_publisher(msg_type, topic, reliable)

    def _publish_ros2_control(self, cmd):
        if not self._ctrl_pubs:
            return
        order = self._ctrl_order
        positions = reorder(cmd.position, order)
        if self._ctrl_active:
            # Velocities first: a controller_manager update between the two messages then
            # sends the new velocities with the old positions (the same command re-sent),
            # not new positions with old velocities.
            pub = self._ctrl_pubs.get('forward_velocity_topic')
            if pub is not None:
                pub.publish(Float64MultiArray(data=reorder(cmd.velocity, order)))
            pub = self._ctrl_pubs.get('forward_command_topic')
            if pub is not None:
                pub.publish(Float64MultiArray(data=positions))
        pub = self._ctrl_pubs.get('trajectory_topic')
        if pub is not None:
            traj = JointTrajectory()
            traj.header.stamp = cmd.header.stamp
            traj.joint_names = [cmd.name[i] for i in order]
            # One point, reached one tick from now: the controller streams it.
            period_ns = int(1e9 / self.get_parameter('rate_hz').value)
            point = JointTrajectoryPoint(positions=positions,
                                         velocities=reorder(cmd.velocity, order))
            point.time_from_start.sec, point.time_from_start.nanosec = divmod(period_ns,
                                                                              10**9)
            traj.points = [point]
            pub.publish(traj)

    # Is the forward controller active? (controller_manager set) ---------------------------
    def _init_controller_watch(self):
        self._ctrl_active = True          # without controller_manager: always publish
        self._resume_pending = False
        self._joints_now = None
        self._cm_future = None
        self._cm_sent = 0.0
        cm = self.get_parameter('controller_manager').value.strip()
        if not cm:
            return
        try:
            from controller_manager_msgs.srv import ListControllers
        except ImportError:
            self.get_logger().warning(
                f'controller_manager = {cm!r}, but controller_manager_msgs is not installed: '
                'gait_node cannot ask whether its controller is active and always publishes')
            return
        self._ctrl_active = False         # until the controller_manager says it is
        self._resume_pending = True
        self._list_request = ListControllers.Request()
        self._cm_client = self.create_client(ListControllers, f'{cm}/list_controllers')
        self._joint_index = {n: i for i, n in enumerate(self._gen.names)}
        self.create_subscription(JointState, 'joint_states',
                                 self._guard.wrap(self._on_joint_states, 'joint_states'),
                                 qos_profile_sensor_data)
        # Wall time: the question is about the controller_manager, not the simulation.
        self.create_timer(CONTROLLER_POLL_S, self._guard.wrap(self._poll_controllers, 'poll'),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _watched_controller(self):
        # 'forward_position_controller/commands' -> 'forward_position_controller'
        parts = self.get_parameter('forward_command_topic').value.strip().strip('/').split('/')
        return parts[-2] if len(parts) >= 2 else parts[0]

    def _on_joint_states(self, msg):
        if len(msg.position) != len(msg.name):
            return
        pos = np.full(len(self._gen.names), np.nan)
        for name, p in zip(msg.name, msg.position):
            i = self._joint_index.get(name)
            if i is not None:
                pos[i] = p
        if np.all(np.isfinite(pos)):
            self._joints_now = pos

    def _poll_controllers(self):
        now = time.monotonic()
        if self._cm_future is not None and not self._cm_future.done():
            if now - self._cm_sent < CONTROLLER_ANSWER_S:
                return
            # No answer (DDS can lose the response to a client it has just matched): ask again.
            self._cm_client.remove_pending_request(self._cm_future)
        if not self._cm_client.service_is_ready():
            return
        self._cm_sent = now
        self._cm_future = self._cm_client.call_async(self._list_request)
        self._cm_future.add_done_callback(self._guard.wrap(self._on_controllers, 'poll'))

    def _on_controllers(self, future):
        result = future.result()
        if result is None:
            return
        name = self._watched_controller()
        active = any(c.name == name and c.state == 'active' for c in result.controller)
        if active == self._ctrl_active:
            return
        self._ctrl_active = active
        if active:
            self.get_logger().info(f'{name} is active: the gait resumes from joint_states')
        else:
            self._resume_pending = True
            self.get_logger().info(f'{name} is not active: forward commands paused, the gait '
                                   'follows joint_states')


def imu_sample(msg, now_s, timeout_s, latency_s):
    """
    Return (sample time s, yaw rad or None, yaw rate rad/s) of a sensor_msgs/Imu, or the problem.

    The quaternion is normalised (scaled first, so finite huge components do not overflow);
    a near-zero or non-finite norm is refused, and orientation_covariance[0] == -1 (no
    orientation, by the message's convention) gives yaw None. The sample time is the header
    stamp when it is plausible (0 <= age < timeout_s on the node clock), else the arrival
    time less latency_s.
    """
    w = msg.angular_velocity.z
    if not math.isfinite(w):
        return f'angular_velocity.z = {w!r} is not finite'
    yaw = None
    if msg.orientation_covariance[0] != -1.0:
        q = msg.orientation
        try:
            yaw = quaternion.yaw(*quaternion.unit(q.x, q.y, q.z, q.w))
        except ValueError as e:
            return str(e)
    stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    age = now_s - stamp_s
    t = stamp_s if 0.0 <= age < timeout_s else now_s - latency_s
    return t, yaw, w


def main(args=None):
    """Run gait_node; returns 1 (one fatal line naming it) on an invalid parameter."""
    return run_node(GaitNode, 'gait_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
