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
sim_node: the PyBullet snake behind the robot's topic interface (docs/interface.md).

Consumes joint_commands (sensor_msgs/JointState); publishes joint_states, odom (the head)
and body/odom (the virtual chassis), TF odom -> base_link (through tf2_ros'
TransformBroadcaster where tf2_ros is installed; a plain /tf publisher where only tf2_msgs
is, e.g. the PyPI rclpy of `make test`), head/imu, head_camera/image_raw and
head_camera/camera_info, /clock when it owns time (publish_clock), and diagnostics on the
absolute /diagnostics (diagnostic_updater's shape: name '<node name>: simulation'). The
physics lives in snake_sim.physics.sim.SnakeSim; this node only wires it up.

Time: the stepping timer runs on the steady (wall) clock, so the node works whether or not
anything publishes /clock. With real_time the simulation follows the wall clock; without,
it runs as fast as it can. Message stamps are simulation time when publish_clock is true
(the simulation is the clock), the node clock otherwise.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState

from snake_gait import quaternion
from snake_gait.callback_guard import CallbackGuard
from snake_gait.commands import JointCommandRejected
from snake_gait.commands import parse_joint_targets
from snake_gait.node_support import FieldParameters, run_node
from snake_sim.evaluation.episode import SeriesRecorder
from snake_sim.evaluation.report import write_json
from snake_sim.physics.params import SimNodeSettings, SimParams
from snake_sim.physics.sensors import advance, CommandFollower, ImuModel
from snake_sim.physics.sim import SnakeSim
from snake_sim.replay.bag import BASE_FRAME, CAMERA_FRAME, camera_info_matrices, IMU_FRAME
from snake_sim.replay.bag import ODOM_FRAME

try:  # tf2_msgs is a ROS package, not on PyPI: TF is skipped (with a warning) without it
    from tf2_msgs.msg import TFMessage
    from geometry_msgs.msg import TransformStamped
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None
try:  # a ROS install has tf2_ros; PyPI's rclpy does not
    from tf2_ros import TransformBroadcaster
except ImportError:  # pragma: no cover - depends on the install
    TransformBroadcaster = None

TICK_S = 0.005             # wall period of the stepping timer, s
MAX_COMMAND_AGE_S = 0.25  # a command stamped further from now than this counts as new
MAX_BACKLOG_S = 0.25       # real time: a longer lag is dropped, not caught up
FAST_BATCH_S = 1.0 / 30.0  # as fast as possible: sim time stepped per timer tick, s
BODY_FRAME = 'virtual_chassis'
LOCKSTEP_REPUBLISH_S = 0.2  # lockstep: while waiting, /clock again this often (wall), s
LOCKSTEP_WARN_S = 5.0       # lockstep: warn once when no command came for this long, s
LOCKSTEP_SETTLE_S = 0.5     # lockstep: the gait's topics matched this long before starting
# Odometry covariances (row-major 6x6, x y z roll pitch yaw). The simulation's odometry is
# its ground truth, exact to float rounding: a tiny variance, not 0 (0 reads as "unknown"
# to some filters). body/odom carries no angular velocity (it is left 0): its variance is
# huge, so that no filter trusts that 0.
GROUND_TRUTH_VARIANCE = 1e-9
UNKNOWN_VARIANCE = 1e6


class SimNode(Node):
    """The simulated snake: joint_commands in, what the robot's sensors would say out."""

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_gait.fields), old names too.
        self._fields = FieldParameters(self)
        self._fields.declare(SimParams, skip=('objects',))   # the scene parameter sets it
        self._fields.declare(SimNodeSettings)
        values = self._fields.values(SimParams)
        values['objects'] = self.get_parameter('scene').value
        try:
            self.sim_params = SimParams(**values)
        except ValueError as e:   # name the parameter, not the dataclass field
            raise ValueError(str(e).replace('objects = ', 'scene = ')) from None
        SimNodeSettings(**self._fields.values(SimNodeSettings))   # ValueError names it
        self._read_live_params()
        self._lockstep = self.get_parameter('lockstep').value
        if self._lockstep and not self._publish_clock:
            raise ValueError('lockstep = true needs publish_clock = true (the simulation '
                             'owns time)')
        self.add_pre_set_parameters_callback(self._fields.pre_set)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self.sim = SnakeSim(self.sim_params, gui=self.get_parameter('gui').value)
        self._names = list(self.sim.joint_names)
        self._known = set(self._names)
        self._follower = CommandFollower(len(self._names), self._extrapolation)
        self._imu = ImuModel(self.sim_params)
        self._index = {n: i for i, n in enumerate(self._names)}
        self._cmd_arrival = None       # node-clock seconds of the last good command
        self._last_cmd = None          # (keys, positions, sim time) of the last command
        self._holding = False
        self._received = 0
        self._rejected = 0
        self._behind_s = 0.0
        self._next = {'state': 0.0, 'camera': 0.0}
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._wall0 = self._wall.now()
        self._sim_at_wall0 = 0.0
        self._node_at_wall0 = self._now_s()
        self._last_diag = (self._wall0, 0.0)
        self._lock = _Lockstep(self.get_parameter('lockstep_period_s').value,
                               self._wall0.nanoseconds * 1e-9)
        self._report_path = self.get_parameter('report_path').value
        self._warmup_s = self.get_parameter('report_warmup_s').value
        self._recorder = None
        self._run_duration_s = self.get_parameter('run_duration_s').value
        self._finished = False
        self._report = None
        self._gait_reports = []        # (sim time it took effect, phase, omega, alpha, ...)
        if self._report_path:
            self._recorder = SeriesRecorder(len(self._names), self.sim_params.n_segments)

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._pub_js = self.create_publisher(JointState, 'joint_states', reliable)
        self._pub_odom = self.create_publisher(Odometry, 'odom', reliable)
        self._pub_body = self.create_publisher(Odometry, 'body/odom', reliable)
        self._pub_imu = self.create_publisher(Imu, 'head/imu', qos_profile_sensor_data)
        self._pub_img = self.create_publisher(Image, 'head_camera/image_raw',
                                              qos_profile_sensor_data)
        self._pub_info = self.create_publisher(CameraInfo, 'head_camera/camera_info',
                                               qos_profile_sensor_data)
        self._pub_clock = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=10))
        # Absolute, as diagnostic_aggregator expects (diagnostic_updater's topic).
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', reliable)
        self._pub_tf = None
        if TransformBroadcaster is not None:
            self._pub_tf = TransformBroadcaster(self, qos=QoSProfile(depth=100))
        elif TFMessage is not None:   # no tf2_ros (PyPI rclpy): the same message by hand
            self._pub_tf = _TfPublisher(self)
        else:
            self.get_logger().warning('tf2_msgs is not installed: TF odom -> base_link is not '
                                      'published (odom is)')
        guard = self._guard = CallbackGuard(self.get_logger())   # no callback kills the node
        self.create_subscription(JointState, 'joint_commands',
                                 guard.wrap(self._on_command, 'joint_commands'), reliable)
        if self._report_path:
            self.create_subscription(JointState, 'gait/state',
                                     guard.wrap(self._on_gait_state, 'gait/state'), reliable)
        self._timer = self.create_timer(TICK_S, guard.wrap(self._tick, 'tick'), clock=self._wall)
        self._clock_timer = None
        if self._lockstep:
            self._clock_timer = self.create_timer(
                self.get_parameter('lockstep_clock_gap_s').value,
                guard.wrap(self._on_clock_timer, 'clock'), clock=self._wall)
            self._clock_timer.cancel()
        self._diag_guarded = guard.wrap(self._publish_diagnostics, 'diagnostics')
        self._diag_timer = self.create_timer(1.0 / self._diag_rate, self._diag_guarded,
                                             clock=self._wall)
        self.get_logger().info(
            f'sim_node: {self.sim_params.n_segments} segments, {self.sim_params.ground} '
            f'ground, scene {",".join(self.sim_params.objects) or "flat"}, '
            f'{self.sim_params.physics_rate_hz:g} Hz physics, '
            f'{"real time" if self._real_time else "as fast as possible"}'
            f'{", publishing /clock" if self._publish_clock else ""}'
            f'{", in lockstep with joint_commands" if self._lockstep else ""}')

    # Parameters -------------------------------------------------------------------------
    def _read_live_params(self):
        g = self.get_parameter
        real_time = g('real_time').value
        if getattr(self, '_real_time', None) is not None and real_time != self._real_time:
            self._wall0 = self._wall.now()
            self._sim_at_wall0 = self.sim.time_s
            self._node_at_wall0 = self._now_s()
        self._real_time = real_time
        self._publish_clock = g('publish_clock').value
        self._camera = g('camera_enabled').value
        self._timeout = g('command_timeout_s').value
        self._extrapolation = g('command_extrapolation_s').value
        if getattr(self, '_follower', None) is not None:
            self._follower.extrapolation_s = self._extrapolation
        self._state_dt = 1.0 / g('state_rate_hz').value
        self._diag_rate = g('diagnostics_rate_hz').value

    def _apply_parameters(self, params):
        self._read_live_params()
        if any(p.name == 'diagnostics_rate_hz' for p in params):
            self._diag_timer.cancel()
            self.destroy_timer(self._diag_timer)
            self._diag_timer = self.create_timer(1.0 / self._diag_rate, self._diag_guarded,
                                                 clock=self._wall)

    def _validate_parameters(self, params):
        for p in params:
            if p.name == 'publish_clock' and not p.value and self._lockstep:
                return SetParametersResult(successful=False,
                                           reason='publish_clock must stay true in lockstep')
        values = self._fields.values(SimNodeSettings)
        values.update({p.name: p.value for p in params if p.name in values})
        try:
            SimNodeSettings(**values)
        except ValueError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    # Input ------------------------------------------------------------------------------
    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_command(self, msg):
        try:
            # Linear checks; velocities clamped so that the extrapolation stays finite.
            cmd = parse_joint_targets(msg.name, msg.position, msg.velocity, self._index,
                                      self.sim_params.joint_limit_rad)
        except JointCommandRejected as e:
            self._rejected += 1
            self.get_logger().warning(f'joint_commands rejected: {e}: ignored',
                                      throttle_duration_sec=2.0)
            return
        vel = None if cmd.velocities is None else np.asarray(cmd.velocities, dtype=float)
        pos = np.asarray(cmd.positions, dtype=float)
        t_cmd = self.sim.time_s - self._command_age(msg.header.stamp)
        last = self._last_cmd
        if last is not None and last[0] == cmd.keys and np.array_equal(last[1], pos):
            # The same positions again: the same command re-sent (ros2_control's topic-based
            # hardware sends its last command every controller_manager update, each stamped
            # anew), followed from its first time, not restarted at every copy.
            t_cmd = last[2]
        self._last_cmd = (cmd.keys, pos, t_cmd)
        self._follower.command(t_cmd, pos, vel, cmd.keys)
        self._cmd_arrival = self._now_s()
        self._received += 1
        if self._holding:
            self.get_logger().info('joint_commands again: following them')
        self._holding = False
        self._apply_command()
        if self._lockstep:
            stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if self._lock.command(stamp_ns) and not self._finished:
                self._advance_period()

    def _command_age(self, stamp):
        # How long before the simulation's present the gait computed this command for. With
        # publish_clock the stamp is sim time. In real time it is node-clock time, mapped onto
        # sim time through the real-time anchor (the simulation follows the steady clock from
        # it): not through "now", which runs ahead of the stepped simulation by up to a timer
        # period and would put a jitter of that size into every command. Run as fast as
        # possible, or with an implausible stamp (none, a bag replayed without --clock, a
        # clock far off), the command counts as new.
        stamp_s = stamp.sec + stamp.nanosec * 1e-9
        if self._publish_clock:
            age = self.sim.time_s - stamp_s
        elif self._real_time:
            age = self.sim.time_s - self._sim_time_of(stamp_s)
        else:
            return 0.0
        if stamp_s <= 0.0 or not abs(age) <= MAX_COMMAND_AGE_S:
            return 0.0
        return age

    def _sim_time_of(self, node_s):
        # Real time: the sim time of node-clock time node_s (s).
        return self._sim_at_wall0 + (node_s - self._node_at_wall0)

    def _node_time_of(self, sim_s):
        # Real time: the node-clock time of sim time sim_s (s).
        return self._node_at_wall0 + (sim_s - self._sim_at_wall0)

    def _apply_command(self):
        pos, vel = self._follower.targets(self.sim.time_s)
        self.sim.set_joint_targets(pos, vel)

    def _on_gait_state(self, msg):
        # The gait's phase, omega and alpha for the report's window, keyed by when they
        # took effect: the stamp in sim-owned time (the gait's tick), else arrival.
        values = dict(zip(msg.name, msg.position))
        if not all(k in values for k in ('phase', 'omega', 'alpha')):
            return
        t = (msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 if self._publish_clock
             else self.sim.time_s)
        if self._gait_reports and t < self._gait_reports[-1][0]:
            return
        self._gait_reports.append((t, values['phase'], values['omega'], values['alpha'],
                                   values.get('gamma', math.nan),
                                   values.get('correction', math.nan)))

    def _check_timeout(self):
        if self._holding or not self._follower.active or self._timeout <= 0.0:
            return
        if self._now_s() - self._cmd_arrival > self._timeout:
            self._holding = True
            self._last_cmd = None
            self.sim.hold_pose()
            self._follower.hold(self.sim.joint_positions)
            self.get_logger().warning(f'no joint_commands for {self._timeout:g} s: holding '
                                      'the pose')

    # Stepping ---------------------------------------------------------------------------
    def _tick(self):
        if self._finished:
            return
        self._check_timeout()
        if self._lockstep:
            self._tick_lockstep()
            return
        dt = self.sim_params.dt_s
        if self._real_time:
            wall = (self._wall.now() - self._wall0).nanoseconds * 1e-9
            target = self._sim_at_wall0 + wall
            lag = target - self.sim.time_s
            if lag > MAX_BACKLOG_S:
                self._behind_s += lag - MAX_BACKLOG_S
                self.get_logger().warning(
                    f'the simulation cannot keep up with real time (behind by {lag:.2f} s): '
                    'dropping the backlog', throttle_duration_sec=5.0)
                self._sim_at_wall0 -= lag - MAX_BACKLOG_S
                target = self.sim.time_s + MAX_BACKLOG_S
            steps = int((target - self.sim.time_s) / dt + 1e-9)
        else:
            steps = max(1, int(round(FAST_BATCH_S / dt)))
        for _ in range(steps):
            self._physics_step()
            if self._finished:
                break

    def _physics_step(self):
        if self._follower.active:
            self._apply_command()
        self.sim.step()
        if self._recorder is not None and self.sim.time_s + 1e-9 >= self._warmup_s:
            self._recorder.record(self.sim)
        self._publish_due()
        if 0.0 < self._run_duration_s <= self.sim.time_s + 1e-9:
            self._finish()

    def _finish(self):
        # The run is over: stop stepping (the servos hold), write the report once.
        self._finished = True
        self.get_logger().info(f'run_duration_s = {self._run_duration_s:g} s of sim time '
                               'reached: the simulation stops')
        self._write_report_once()

    def _write_report_once(self):
        if self._report is not None or self._recorder is None:
            return
        try:
            self._report = self.write_report() or {}
        except (OSError, ValueError) as e:
            self._report = {}
            self.get_logger().error(f'report_path {self._report_path!r}: not written: {e}')

    def _tick_lockstep(self):
        # Wall-clock side of the lockstep: the first period needs no command (gait_node's
        # timer first fires one period after it starts), but it waits for the gait to be
        # there (so that it hears the first IMU samples, as in process); then, while
        # waiting, the clock is republished so that a gait_node started late hears it.
        lock = self._lock
        now = self._wall.now().nanoseconds * 1e-9
        if lock.periods == 0:
            if self._gait_connected(now):
                self._advance_period()
            else:
                warning = lock.stalled(now)
                if warning:
                    self.get_logger().warning(warning)
            return
        if now - lock.last_clock_wall_s >= LOCKSTEP_REPUBLISH_S:
            self._publish_clock_msg()
        warning = lock.stalled(now)
        if warning:
            self.get_logger().warning(warning)

    def _gait_connected(self, now):
        # A publisher of joint_commands and a subscriber of /clock and head/imu, matched
        # for LOCKSTEP_SETTLE_S (discovery finishes on both sides); without an IMU
        # subscriber, after LOCKSTEP_WARN_S anyway (a gait that reads no IMU).
        lock = self._lock
        ready = (self.count_publishers(self.resolve_topic_name('joint_commands')) > 0
                 and self._pub_clock.get_subscription_count() > 0)
        if ready and self._pub_imu.get_subscription_count() == 0:
            ready = now - lock.since_wall_s >= LOCKSTEP_WARN_S
        if not ready:
            lock.matched_wall_s = None
            return False
        if lock.matched_wall_s is None:
            lock.matched_wall_s = now
        return now - lock.matched_wall_s >= LOCKSTEP_SETTLE_S

    def _advance_period(self):
        # Every physics step up to the end of the period, then the clock at exactly its end.
        lock = self._lock
        end_s = (lock.clock_ns + lock.period_ns) * 1e-9
        dt = self.sim_params.dt_s
        while (self.sim.step_count + 1) * dt <= end_s + 1e-9 and not self._finished:
            self._physics_step()
        lock.advanced(self._wall.now().nanoseconds * 1e-9)
        # The clock goes out lockstep_clock_gap_s (wall) later, not now: DDS keeps no order
        # between topics, and an IMU sample that reaches gait_node after the clock misses
        # its tick (runs then stop repeating).
        lock.clock_pending = True
        self._clock_timer.reset()

    def _on_clock_timer(self):
        self._clock_timer.cancel()
        if self._lock.clock_pending:
            self._publish_clock_msg()

    def _publish_clock_msg(self):
        self._lock.clock_pending = False
        self._lock.last_clock_wall_s = self._wall.now().nanoseconds * 1e-9
        self._pub_clock.publish(ClockMsg(clock=Time(nanoseconds=self._lock.clock_ns).to_msg()))

    def _stamp(self):
        if self._publish_clock:
            return Time(nanoseconds=int(round(self.sim.time_s * 1e9))).to_msg()
        return self.get_clock().now().to_msg()

    def _publish_due(self):
        t = self.sim.time_s
        stamp = None
        if self._publish_clock and not self._lockstep:
            stamp = self._stamp()
            self._pub_clock.publish(ClockMsg(clock=stamp))
        for sample in self._imu.update(t, self.sim.imu):
            self._publish_imu(sample)
        due_state = t + 1e-9 >= self._next['state']
        due_cam = self._camera and t + 1e-9 >= self._next['camera']
        if not (due_state or due_cam):
            return
        stamp = stamp or self._stamp()
        if due_state:
            self._next['state'] = advance(self._next['state'], self._state_dt, t)
            self._publish_state(stamp)
        if due_cam:
            self._next['camera'] = advance(self._next['camera'],
                                           1.0 / self.sim_params.camera_rate_hz, t)
            self._publish_camera(stamp)

    # Output -----------------------------------------------------------------------------
    def _publish_state(self, stamp):
        sim = self.sim
        js = JointState()
        js.header.stamp = stamp
        js.name = self._names
        js.position = sim.joint_positions.tolist()
        js.velocity = sim.joint_velocities.tolist()
        js.effort = sim.joint_efforts.tolist()
        self._pub_js.publish(js)
        self._pub_odom.publish(self._odometry(
            stamp, BASE_FRAME, sim.head_position, sim.head_quaternion,
            sim.head_linear_velocity, sim.head_angular_velocity))
        yaw = sim.body_yaw
        q_body = (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))
        com_v = sim.com_velocity
        self._pub_body.publish(self._odometry(stamp, BODY_FRAME, sim.com_position, q_body,
                                              com_v, np.zeros(3), angular_known=False))
        if self._pub_tf is not None:
            tf = TransformStamped()
            tf.header.stamp = stamp
            tf.header.frame_id = ODOM_FRAME
            tf.child_frame_id = BASE_FRAME
            p, q = sim.head_position, sim.head_quaternion
            tf.transform.translation.x, tf.transform.translation.y = float(p[0]), float(p[1])
            tf.transform.translation.z = float(p[2])
            (tf.transform.rotation.x, tf.transform.rotation.y, tf.transform.rotation.z,
             tf.transform.rotation.w) = (float(v) for v in q)
            self._pub_tf.sendTransform(tf)

    @staticmethod
    def _odometry(stamp, child, pos, quat, v_world, w_world, angular_known=True):
        r = quaternion.matrix(quat)
        v = r.T @ np.asarray(v_world, dtype=float)
        w = r.T @ np.asarray(w_world, dtype=float)
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = ODOM_FRAME
        msg.child_frame_id = child
        pp = msg.pose.pose
        pp.position.x, pp.position.y, pp.position.z = (float(x) for x in pos)
        pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w = (
            float(x) for x in quat)
        tw = msg.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = (float(x) for x in v)
        tw.angular.x, tw.angular.y, tw.angular.z = (float(x) for x in w)
        msg.pose.covariance = odometry_covariance(True)
        msg.twist.covariance = odometry_covariance(angular_known)
        return msg

    def _publish_imu(self, sample):
        # Stamped with when the sample was taken (a driver's stamp), not when it is sent.
        if self._publish_clock:
            stamp = Time(nanoseconds=int(round(sample.t_s * 1e9))).to_msg()
        elif self._real_time:
            stamp = Time(nanoseconds=int(round(self._node_time_of(sample.t_s) * 1e9))).to_msg()
        else:
            late_ns = int(round((self.sim.time_s - sample.t_s) * 1e9))
            stamp = Time(nanoseconds=self.get_clock().now().nanoseconds - late_ns).to_msg()
        msg = Imu()
        msg.header.stamp = stamp
        msg.header.frame_id = IMU_FRAME
        q = sample.orientation if sample.orientation is not None else (0.0, 0.0, 0.0, 0.0)
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q
        msg.orientation_covariance = list(self._imu.orientation_covariance(sample.t_s))
        (msg.angular_velocity.x, msg.angular_velocity.y,
         msg.angular_velocity.z) = sample.angular_velocity
        msg.angular_velocity_covariance = list(
            self._imu.angular_velocity_covariance(sample.t_s))
        (msg.linear_acceleration.x, msg.linear_acceleration.y,
         msg.linear_acceleration.z) = sample.linear_acceleration
        self._pub_imu.publish(msg)

    def _publish_camera(self, stamp):
        sp = self.sim_params
        rgb = self.sim.render_camera()
        img = Image()
        img.header.stamp = stamp
        img.header.frame_id = CAMERA_FRAME
        img.height, img.width = rgb.shape[0], rgb.shape[1]
        img.encoding = 'rgb8'
        img.is_bigendian = 0
        img.step = rgb.shape[1] * 3
        img.data = rgb.tobytes()
        self._pub_img.publish(img)
        info = CameraInfo()
        info.header = img.header
        info.height, info.width = img.height, img.width
        info.distortion_model = 'plumb_bob'
        info.d = [0.0] * 5
        info.k, info.r, info.p = camera_info_matrices(sp.camera_width_px, sp.camera_height_px,
                                                      sp.camera_hfov_rad)
        self._pub_info.publish(info)

    def _publish_diagnostics(self):
        now = self._wall.now()
        wall0, sim0 = self._last_diag
        wall = (now - wall0).nanoseconds * 1e-9
        rtf = (self.sim.time_s - sim0) / wall if wall > 0 else 0.0
        self._last_diag = (now, self.sim.time_s)
        status = DiagnosticStatus(name=f'{self.get_name()}: simulation',
                                  hardware_id='pybullet')
        status.level = DiagnosticStatus.OK
        status.message = 'running'
        if self._holding:
            status.level = DiagnosticStatus.WARN
            status.message = 'no joint_commands: holding the pose'
        elif self._real_time and self._behind_s > 0.0:
            status.level = DiagnosticStatus.WARN
            status.message = 'slower than real time'
        age = None if self._cmd_arrival is None else self._now_s() - self._cmd_arrival
        values = {
            'sim_time_s': f'{self.sim.time_s:.3f}', 'real_time_factor': f'{rtf:.2f}',
            'physics_steps': str(self.sim.step_count),
            'commands_received': str(self._received), 'commands_rejected': str(self._rejected),
            'command_age_s': 'none' if age is None else f'{age:.3f}',
            'dropped_backlog_s': f'{self._behind_s:.3f}',
        }
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self._stamp()
        msg.status = [status]
        self._pub_diag.publish(msg)

    def write_report(self):
        """Write report.json (snake-sim's metrics of the recorded ground truth); return it."""
        if self._recorder is None or self._recorder.n < 2:
            return None
        sp = self.sim_params
        if self._gait_reports:
            self._recorder.set_gait(*zip(*self._gait_reports))
        series = self._recorder.series(sp)
        wall = (self._wall.now() - self._wall0).nanoseconds * 1e-9
        report = sim_node_report(series, sp, self._warmup_s, {
            'source': 'sim_node', 'lockstep': self._lockstep,
            'real_time': self._real_time, 'sim_time_s': self.sim.time_s,
            'wall_time_s': wall, 'physics_steps': self.sim.step_count,
            'commands_received': self._received, 'commands_rejected': self._rejected,
            'gait_reports': len(self._gait_reports),
            'command_extrapolation_s': self._extrapolation,
            'lockstep_periods': self._lock.periods if self._lockstep else None,
            'lockstep_period_s': self._lock.period_ns * 1e-9 if self._lockstep else None,
            'lockstep_late_commands': self._lock.late if self._lockstep else None})
        write_json(self._report_path, report)

        self.get_logger().info(f'report written to {self._report_path}')
        return report

    def destroy_node(self):
        """Write the report (if asked for), close the simulation, then destroy the node."""
        if getattr(self, 'sim', None) is not None:
            self._write_report_once()
            self.sim.close()
            self.sim = None
        return super().destroy_node()


class _TfPublisher:
    """tf2_ros.TransformBroadcaster's sendTransform on a plain /tf publisher (no tf2_ros)."""

    def __init__(self, node):
        self._pub = node.create_publisher(TFMessage, '/tf', QoSProfile(depth=100))

    def sendTransform(self, transform):  # noqa: N802 - tf2_ros' name
        self._pub.publish(TFMessage(transforms=[transform]))


def odometry_covariance(angular_known=True):
    """Return a 6x6 row-major covariance: ground truth, angular part unknown if asked."""
    cov = [0.0] * 36
    for i in range(6):
        cov[7 * i] = GROUND_TRUTH_VARIANCE if i < 3 or angular_known else UNKNOWN_VARIANCE
    return cov


class _Lockstep:
    """The bookkeeping of sim-owned time in lockstep (pure): periods, commands, stalls."""

    def __init__(self, period_s, wall_s):
        self.period_ns = int(round(period_s * 1e9))
        self.clock_ns = 0          # the time published last: periods x period
        self.periods = 0
        self.late = 0              # commands stamped before the current period
        self.first_command = False
        self.last_clock_wall_s = wall_s
        self.since_wall_s = wall_s
        self.matched_wall_s = None
        self.clock_pending = False
        self._warned = False

    def command(self, stamp_ns):
        """Return True if a command stamped stamp_ns (ns) opens the next period."""
        if self.periods == 0 or stamp_ns < self.clock_ns:
            self.late += self.periods > 0
            return False
        self.first_command = True
        return True

    def advanced(self, wall_s):
        """Count one period done at wall time wall_s (s)."""
        self.periods += 1
        self.clock_ns = self.periods * self.period_ns
        self.since_wall_s = wall_s
        self._warned = False

    def stalled(self, wall_s):
        """Return a warning (once per stall) when no command came for LOCKSTEP_WARN_S."""
        if self._warned or wall_s - self.since_wall_s < LOCKSTEP_WARN_S:
            return None
        self._warned = True
        what = ('no gait (joint_commands publisher, /clock subscriber) yet'
                if self.periods == 0 else 'no joint_commands yet' if not self.first_command
                else 'no joint_commands for this period')
        return (f'lockstep: {what} after {LOCKSTEP_WARN_S:g} s (wall): the simulation waits '
                f'at {self.clock_ns * 1e-9:.3f} s; is gait_node running with use_sim_time?')


def sim_node_report(series, sim_params, warmup_s, run_info):
    """Return the report.json dict of sim_node's recorded series (snake-sim's metrics)."""
    from snake_sim.evaluation.metrics import metrics_after_warmup
    from snake_sim.evaluation.report import SCHEMA
    sp = sim_params
    out = {'schema': SCHEMA}
    out.update(metrics_after_warmup(series, warmup_s, sp.body_length_m, sp.physics_rate_hz))
    wall = run_info.get('wall_time_s') or 0.0
    out['real_time_factor'] = run_info['sim_time_s'] / wall if wall > 0 else None
    out['wall_time_s'] = wall
    gait = {k: float(series[k][-1]) for k in ('omega', 'alpha', 'gamma')}
    out['params'] = {'gait': gait, 'sim': sp.to_dict(), 'run': dict(run_info)}
    return out


def main(args=None):
    """Run sim_node; returns 1 (one fatal line naming it) on an invalid parameter."""
    return run_node(SimNode, 'sim_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
