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
(geometry_msgs/Twist), head/imu (sensor_msgs/Imu, for the feedback correction),
actuation/timing (std_msgs/Float64MultiArray [lead_s, frame_period_s], latched:
what driver_node, or sim_node's simulated board, reports of its command path; then
joint_commands are stamped and computed that far ahead, docs/gait.md) and every gait setting
as a parameter. Outputs: joint_commands and gait/state (sensor_msgs/JointState);
for ros2_control, optionally (off by default) std_msgs/Float64MultiArray on
forward_command_topic (positions) and forward_velocity_topic (velocities) and
trajectory_msgs/JointTrajectory on trajectory_topic, in the joint order of controller_joints
(docs/gait.md, "ros2_control"). With controller_manager set it asks that controller_manager
whether forward_command_topic's controller (else trajectory_topic's) is active; while it is
not (a posture move of another controller), those topics are silent; when it is active again
the stream holds where joint_states has the joints, then fades into the gait on a plan fixed
in time (snake_gait.ros2_control.Fade; docs/ros2_control.md). The logic is in snake_gait.loop (and
the generator it drives); this node only wires it up.
"""

import dataclasses
import time

from geometry_msgs.msg import Twist
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from snake_common.callback_guard import CallbackGuard
from snake_common.node_support import check_file, check_node, check_topic, FieldParameters
from snake_common.node_support import OutputCheck
from snake_common.node_support import ParameterFlow, run_node
from snake_gait.correction_modes import check_correction, check_correction_table
from snake_gait.loop import GaitLoop, LogLine
from snake_gait.messages import gait_state, joint_commands, rclpy_types
from snake_gait.messages import STATE_NAMES  # noqa: F401 - gait/state's names, as before
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.params import GaitParams
from snake_gait.ros2_control import controller_order, Fade, forward_step, reorder
from snake_gait.ros2_control import resume_fade, stream_segment
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

CONTROLLER_POLL_S = 0.2     # controller_manager set: list_controllers every this, s (wall)
CONTROLLER_ANSWER_S = 2.0   # a list_controllers call unanswered this long is sent again, s
_GAIT_FIELDS = {f.name for f in dataclasses.fields(GaitParams)}


def _head_correction_false_is_off(params):
    # `ros2 param set ... head_correction off` sends YAML false: store it as the mode 'off'.
    return [Parameter('head_correction', value='off')
            if p.name == 'head_correction' and p.value is False else p for p in params]


class GaitNode(Node):
    """Turns omega, alpha, gamma and the gait parameters into joint_commands."""

    # Set by _init_controller_watch (ros2_control: is the forward controller active?).
    _resume_pending: bool
    _joints_now: np.ndarray | None
    _fade: Fade | None

    def __init__(self, **kwargs):
        super().__init__('gait_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_common.fields).
        self._fields = FieldParameters(self)
        # Dynamic typing: a bare `head_correction:=off` arrives as YAML false.
        self._fields.declare(GaitParams, dynamic_typing=('head_correction',))
        self._fields.declare(GaitNodeSettings, skip=('controller_joints',))
        if self.get_parameter('head_correction').value is False:
            self.set_parameters([Parameter('head_correction', value='off')])
        # Raises ValueError (naming the field or file) for an invalid combination at start-up.
        self._params = self._gait_params_from()
        check_file('correction_table', self._params.correction_table,
                   lambda _path: check_correction_table(self._params))
        self._settings = self._settings_from()
        for key in ('forward_command_topic', 'forward_velocity_topic', 'trajectory_topic'):
            check_topic(self, key, getattr(self._settings, key))
        if self._settings.controller_manager.strip():
            check_node('controller_manager', self._settings.controller_manager)
        # The rules (inputs, watchdog, IMU queue, dt, throttling) are snake_gait.loop's.
        self._loop = GaitLoop(self._params, self._settings)
        self._outputs = OutputCheck(self)
        self._types = rclpy_types()
        ParameterFlow(self, self._fields, self._check_settings, self._apply_parameters,
                      pre=_head_correction_false_is_off)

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
        # Latched: the driver publishes it once, whenever it (re)starts its link.
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(Float64MultiArray, 'actuation/timing',
                                 guard.wrap(self._on_actuation_timing, 'actuation/timing'),
                                 latched)
        self._tick_guarded = guard.wrap(self._tick, 'tick')
        self._timer = self.create_timer(1.0 / self._settings.rate_hz, self._tick_guarded)
        self._init_ros2_control()
        self._init_controller_watch()
        self.get_logger().info(
            f'gait_node: {self._params.n_segments} segments, {len(self._loop.names)} joints '
            f'at {self._settings.rate_hz:g} Hz, gait {self._params.gait}, head '
            f'correction {self._params.head_correction}')

    # Parameters -------------------------------------------------------------------------
    def _gait_params_from(self, given=None):
        params = GaitParams(**self._fields.values(GaitParams, given))
        # GaitParams checks the mode's name; whether it can be built (its table) is checked
        # here, before a change is accepted.
        check_correction(params)
        return params

    def _settings_from(self, given=None):
        values = self._fields.values(GaitNodeSettings, given)
        if 'controller_joints' in values:
            values['controller_joints'] = tuple(values['controller_joints'])
        return GaitNodeSettings(**values)

    def _check_settings(self, values):
        # A candidate set ({parameter name: value}): every value checked, files and topics
        # too, before anything is applied (snake_common.node_support.ParameterFlow).
        params = self._gait_params_from(values)
        settings = self._settings_from(values)
        if 'controller_joints' in values:
            controller_order(values['controller_joints'], self._loop.names)
        for key in ('forward_command_topic', 'forward_velocity_topic', 'trajectory_topic'):
            check_topic(self, key, values[key])
        check_file('correction_table', params.correction_table,
                   lambda _path: check_correction_table(params))
        return params, settings

    def _apply_parameters(self, built, names):
        params, settings = built
        if names & _GAIT_FIELDS:
            self._params = params
            self._loop.set_params(self._params)
        old = self._settings
        self._settings = settings
        self._loop.set_settings(self._settings)
        if names & {'forward_command_topic', 'forward_velocity_topic', 'trajectory_topic',
                    'controller_joints'}:
            self._make_ros2_control_publishers()
        if self._settings.rate_hz != old.rate_hz:
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / self._settings.rate_hz,
                                            self._tick_guarded)

    # Inputs -----------------------------------------------------------------------------
    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _log(self, lines: 'tuple[LogLine, ...] | list[LogLine]'):
        logger = self.get_logger()
        for level, text in lines:
            if level == 'info':      # rclpy wants one severity per call site
                logger.info(text)
            else:
                logger.warning(text)

    def _on_gait_command(self, msg):
        self._log(self._loop.gait_command(msg.name, msg.position, self._now_s()))

    def _on_cmd_vel(self, msg):
        self._log(self._loop.cmd_vel(msg.linear.x, msg.angular.z, self._now_s()))

    def _on_actuation_timing(self, msg):
        self._log(self._loop.actuation_timing(list(msg.data)))

    def _on_imu(self, msg):
        self._log(self._loop.imu(*imu_reading(msg), self._now_s()))

    # Output -----------------------------------------------------------------------------
    def _tick(self):
        now = self.get_clock().now()
        tick = self._loop.tick(now.nanoseconds)
        self._log(tick.log)
        # The gait as computed (the generator runs on, followed or not), for the segments.
        raw = out = tick.output
        now_s = now.nanoseconds * 1e-9
        if self._ctrl_active and self._resume_pending:
            if self._joints_now is not None:
                # The first tick with the controller back (another one moved the joints):
                # from where the joints are, on a plan fixed now (held, then faded in).
                p = self._params
                self._fade = resume_fade(self._joints_now, now_s, p.joint_limit_rad,
                                         p.servo_max_speed_rad_s)
                self._resume_pending = False
            else:
                # Where the joints are is not known yet: streaming the gait now would move
                # them from wherever they are to the gait's pose in one update. Nothing is
                # streamed until joint_states come (_publish_ros2_control).
                self.get_logger().warning(
                    'the controller is active but no joint_states have come yet: the stream '
                    'waits for them, so that it starts from where the joints are',
                    throttle_duration_sec=5.0)
        if self._fade is not None:
            if self._fade.done(now_s):
                self._fade = None
            else:
                pos, vel = self._fade.apply(now_s, out.positions, out.velocities)
                out = out._replace(positions=np.array(pos), velocities=np.array(vel))

        # snake_gait.messages builds both, for this node and for snake-sim's bags. Checked at
        # the boundary: a non-finite value is never published (one line says so).
        # For the time the output is for: the tick, or the command path's lead ahead of it.
        msg = joint_commands(self._types,
                             now.nanoseconds + int(round(self._loop.command_lead_s * 1e9)), out)
        state = gait_state(self._types, now.nanoseconds, out)
        if self._outputs.finite('joint_commands', msg.name, msg.position, msg.velocity):
            self._pub_cmd.publish(msg)
            self._publish_ros2_control(msg, raw)
        if self._outputs.finite('gait/state', state.name, state.position):
            self._pub_state.publish(state)

    # ros2_control outputs (off by default) ------------------------------------------------
    def _init_ros2_control(self):
        names = list(self._loop.names)
        self._ctrl_pubs = {}
        self._ctrl_order = list(range(len(names)))
        self._last_stream = None      # (tick ns, velocities) of the last streamed segment
        self._fields.declare(GaitNodeSettings, only=('controller_joints',),
                             values={'controller_joints': names})
        self._make_ros2_control_publishers()

    def _make_ros2_control_publishers(self):
        # Raises ValueError (naming controller_joints) at start-up; live changes were
        # checked by _check_settings.
        self._ctrl_order = controller_order(self._settings.controller_joints,
                                            self._loop.names)
        for pub in self._ctrl_pubs.values():
            self.destroy_publisher(pub)
        self._ctrl_pubs = {}
        self._last_stream = None
        self._last_forward = None     # the last forward command's positions (forward_step)
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        for key, msg_type in (('forward_command_topic', Float64MultiArray),
                              ('forward_velocity_topic', Float64MultiArray),
                              ('trajectory_topic', JointTrajectory)):
            topic = getattr(self._settings, key).strip()
            if topic:
                self._ctrl_pubs[key] = self.create_publisher(msg_type, topic, reliable)

    def _publish_ros2_control(self, cmd, raw):
        if not self._ctrl_pubs:
            return
        order = self._ctrl_order
        # Active, and resumed from where the joints are (not waiting for joint_states).
        streaming = self._ctrl_active and not self._resume_pending
        if streaming:
            positions, velocities = reorder(cmd.position, order), reorder(cmd.velocity, order)
            if 'forward_command_topic' in self._ctrl_pubs:
                # No joint further from the last forward command than the servo goes in a
                # tick (a late tick would be a step: the controller holds the last command).
                positions, velocities = forward_step(
                    self._last_forward, positions, velocities,
                    self._params.servo_max_speed_rad_s, 1.0 / self._settings.rate_hz)
                self._last_forward = positions
            # Velocities first: a controller_manager update between the two messages then
            # sends the new velocities with the old positions (the same command re-sent),
            # not new positions with old velocities.
            pub = self._ctrl_pubs.get('forward_velocity_topic')
            if pub is not None:
                pub.publish(Float64MultiArray(data=velocities))
            pub = self._ctrl_pubs.get('forward_command_topic')
            if pub is not None:
                pub.publish(Float64MultiArray(data=positions))
        pub = self._ctrl_pubs.get('trajectory_topic')
        if pub is not None and streaming:
            pub.publish(self._trajectory(cmd, raw, order))

    def _trajectory(self, cmd, raw, order):
        # One tick's segment, streamed: the controller samples it at every update, so what
        # leaves an update is the gait's target for that update (stream_segment), stamped
        # late by the controller's one-update lead. Built from the gait as computed (raw):
        # a resume's fade (cmd is faded) is applied to every point.
        period_s = 1.0 / self._settings.rate_hz
        vel = reorder(raw.velocities, order)
        tick_ns = cmd.header.stamp.sec * 10**9 + cmd.header.stamp.nanosec
        acc = None
        previous = self._last_stream
        if previous is not None and 0.0 < (tick_ns - previous[0]) * 1e-9 <= 3.0 * period_s:
            # The curvature from the last two ticks, as the robot's chain takes it.
            gap_s = (tick_ns - previous[0]) * 1e-9
            acc = [(v - u) / gap_s for v, u in zip(vel, previous[1])]
        self._last_stream = (tick_ns, vel)
        fade = self._fade
        if fade is not None:
            fade = fade._replace(hold=tuple(fade.hold[i] for i in order))
        points = stream_segment(reorder(raw.positions, order), vel, period_s,
                                self._params.joint_limit_rad, acc,
                                self._params.servo_max_speed_rad_s, tick_ns * 1e-9, fade,
                                raw.omega)
        traj = JointTrajectory()
        stamp_ns = tick_ns + int(round(self._settings.trajectory_stamp_offset_s * 1e9))
        if cmd.header.stamp.sec or cmd.header.stamp.nanosec:   # 0: "now" to the controller
            traj.header.stamp.sec, traj.header.stamp.nanosec = divmod(stamp_ns, 10**9)
        traj.joint_names = [cmd.name[i] for i in order]
        for t_s, pos, vel in points:
            point = JointTrajectoryPoint(positions=pos, velocities=vel)
            point.time_from_start.sec, point.time_from_start.nanosec = divmod(
                int(round(t_s * 1e9)), 10**9)
            traj.points.append(point)
        return traj

    # Is the forward controller active? (controller_manager set) ---------------------------
    def _init_controller_watch(self):
        self._ctrl_active = True          # without controller_manager: always publish
        self._resume_pending = False
        self._joints_now = None
        self._fade = None
        self._cm_future = None
        self._cm_sent = 0.0
        cm = self._settings.controller_manager.strip()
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
        self._joint_index = {n: i for i, n in enumerate(self._loop.names)}
        self.create_subscription(JointState, 'joint_states',
                                 self._guard.wrap(self._on_joint_states, 'joint_states'),
                                 qos_profile_sensor_data)
        # Wall time: the question is about the controller_manager, not the simulation.
        self.create_timer(CONTROLLER_POLL_S, self._guard.wrap(self._poll_controllers, 'poll'),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _watched_controller(self):
        # 'forward_position_controller/commands' -> 'forward_position_controller'; the
        # trajectory stream's controller when there is no forward stream.
        topic = (self._settings.forward_command_topic.strip() or
                 self._settings.trajectory_topic.strip())
        parts = topic.strip('/').split('/')
        return parts[-2] if len(parts) >= 2 else parts[0]

    def _on_joint_states(self, msg):
        if len(msg.position) != len(msg.name):
            return
        pos = np.full(len(self._loop.names), np.nan)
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
            self.get_logger().info(f'{name} is active: the stream resumes from joint_states, '
                                   'held, then faded into the gait')
        else:
            self._resume_pending = True
            self._fade = None
            self._last_forward = None     # the resume starts from the joints, not from it
            self.get_logger().info(f'{name} is not active: its stream paused; it resumes from '
                                   'joint_states')


def imu_reading(msg: Imu) -> tuple[int, int, tuple[float, float, float, float] | None, float]:
    """
    Unpack a sensor_msgs/Imu for GaitLoop.imu: stamp sec, nanosec, orientation, yaw rate.

    The orientation is None when orientation_covariance[0] == -1 (no orientation, by the
    message's convention).
    """
    q = msg.orientation
    orientation = None if msg.orientation_covariance[0] == -1.0 else (q.x, q.y, q.z, q.w)
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, orientation,
            msg.angular_velocity.z)


def main(args=None):
    """Run gait_node; returns 1 (one fatal line naming it) on an invalid parameter."""
    return run_node(GaitNode, 'gait_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
