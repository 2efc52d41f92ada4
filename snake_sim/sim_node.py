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
and body/odom (the virtual chassis), TF odom -> base_link and base_link -> virtual_chassis
(through tf2_ros' TransformBroadcaster where tf2_ros is installed; a plain /tf publisher
where only tf2_msgs is, e.g. the PyPI rclpy of `make test`), head/imu, head_camera/image_raw and
head_camera/camera_info, /clock when it owns time (publish_clock), and diagnostics on the
absolute /diagnostics (diagnostic_updater's shape: name '<node name>: simulation'). The
physics lives in snake_sim.physics.sim.SnakeSim, the messages are built by
snake_sim.messages (which the bag writer shares); this node only wires it up.

Time: the stepping timer runs on the steady (wall) clock, so the node works whether or not
anything publishes /clock. With real_time the simulation follows the wall clock; without,
it runs as fast as it can. Message stamps are simulation time when publish_clock is true
(the simulation is the clock), the node clock otherwise.
"""

import math
import typing

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState

from snake_common.callback_guard import CallbackGuard
from snake_common.diagnostics import diagnostic_array
from snake_common.node_support import FieldParameters, ParameterFlow, run_node
from snake_gait.commands import JointCommandRejected
from snake_gait.commands import parse_joint_targets
from snake_gait.messages import rclpy_types, time_msg
from snake_sim import messages
from snake_sim.evaluation.episode import SeriesRecorder
from snake_sim.evaluation.report import write_json
from snake_sim.physics.actuation import make_actuation
from snake_sim.physics.params import SimNodeSettings, SimParams
from snake_sim.physics.sensors import advance, ImuModel
from snake_sim.physics.sim import SnakeSim
from std_msgs.msg import Float64MultiArray

if typing.TYPE_CHECKING:   # imported where it is used: only behind a serial line
    from snake_sim.hil.serial_bridge import SerialBridge

try:  # tf2_msgs is a ROS package, not on PyPI: TF is skipped (with a warning) without it
    from tf2_msgs.msg import TFMessage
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
LOCKSTEP_REPUBLISH_S = 0.2  # lockstep: while waiting, /clock again this often (wall), s
LOCKSTEP_WARN_S = 5.0       # lockstep: warn once when no command came for this long, s
LOCKSTEP_SETTLE_S = 0.5     # lockstep: the gait's topics matched this long before starting


class SimNode(Node):
    """The simulated snake: joint_commands in, what the robot's sensors would say out."""

    # Set by _open_serial_line (serial_port): the board's joints in the simulation's order.
    _serial_index: list[int]

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_common.fields); what the node
        # reads is the two objects built from them (ValueError names a bad field), and
        # _settings follows every accepted set (ParameterFlow).
        self._fields = FieldParameters(self)
        self._fields.declare(SimParams, skip=('objects',))   # the scene parameter sets it
        self._fields.declare(SimNodeSettings)
        own = self._fields.values(SimNodeSettings)
        values = self._fields.values(SimParams)
        values['objects'] = own['scene']
        try:
            self.sim_params = SimParams(**values)
        except ValueError as e:   # name the parameter, not the dataclass field
            raise ValueError(str(e).replace('objects = ', 'scene = ')) from None
        self._settings = SimNodeSettings(**own)
        if self._settings.lockstep and not self._settings.publish_clock:
            raise ValueError('lockstep = true needs publish_clock = true (the simulation '
                             'owns time)')
        self._bridge: SerialBridge | None = None   # the serial line behind which it stands
        ParameterFlow(self, self._fields, self._check_settings, self._apply_parameters)

        settings = self._settings
        self.sim = SnakeSim(self.sim_params, gui=settings.gui)
        self._names = list(self.sim.joint_names)
        self._known = set(self._names)
        self._follower = make_actuation(settings.actuation, self._names,
                                        settings.command_extrapolation_s,
                                        phase_s=settings.actuation_phase_s,
                                        baud=settings.actuation_baud,
                                        step_s=self.sim_params.dt_s,
                                        servo_class=settings.actuation_servo_class)
        self._imu = ImuModel(self.sim_params)
        self._index = {n: i for i, n in enumerate(self._names)}
        self._types = rclpy_types()
        self._chain = messages.ros_chain(self.sim_params)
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
        self._lock = _Lockstep(settings.lockstep_period_s, self._wall0.nanoseconds * 1e-9)
        self._recorder: SeriesRecorder | None = None
        self._finished = False
        self._report: dict | None = None
        # (sim time it took effect, phase, omega, alpha, gamma, correction)
        self._gait_reports: list[tuple[float, ...]] = []
        if settings.report_path:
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
        timing = getattr(self._follower, 'timing', None)
        if timing is not None:
            # A simulated board reports its command path as driver_node does (latched).
            self._pub_timing = self.create_publisher(
                Float64MultiArray, 'actuation/timing',
                QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL))
            self._pub_timing.publish(Float64MultiArray(data=list(timing)))
        self._pub_tf = None
        if TransformBroadcaster is not None:
            self._pub_tf = TransformBroadcaster(self, qos=QoSProfile(depth=100))
        elif TFMessage is not None:   # no tf2_ros (PyPI rclpy): the same message by hand
            self._pub_tf = _TfPublisher(self)
        else:
            self.get_logger().warning('tf2_msgs is not installed: TF odom -> base_link -> '
                                      'virtual_chassis is not published (odom is)')
        guard = self._guard = CallbackGuard(self.get_logger())   # no callback kills the node
        if settings.serial_port:
            self._bridge = self._open_serial_line()
        else:
            self.create_subscription(JointState, 'joint_commands',
                                     guard.wrap(self._on_command, 'joint_commands'), reliable)
        if settings.report_path:
            self.create_subscription(JointState, 'gait/state',
                                     guard.wrap(self._on_gait_state, 'gait/state'), reliable)
        self._timer = self.create_timer(TICK_S, guard.wrap(self._tick, 'tick'), clock=self._wall)
        # lockstep: the /clock of a period goes out lockstep_clock_gap_s after its messages.
        self._clock_timer = self.create_timer(
            settings.lockstep_clock_gap_s, guard.wrap(self._on_clock_timer, 'clock'),
            clock=self._wall) if settings.lockstep else None
        if self._clock_timer is not None:
            self._clock_timer.cancel()
        self._diag_guarded = guard.wrap(self._publish_diagnostics, 'diagnostics')
        self._diag_timer = self.create_timer(1.0 / settings.diagnostics_rate_hz,
                                             self._diag_guarded, clock=self._wall)
        self.get_logger().info(
            f'sim_node: {self.sim_params.n_segments} segments, {self.sim_params.ground} '
            f'ground, scene {",".join(self.sim_params.objects) or "flat"}, '
            f'{self.sim_params.physics_rate_hz:g} Hz physics, '
            f'{"real time" if settings.real_time else "as fast as possible"}'
            f'{", publishing /clock" if settings.publish_clock else ""}'
            f'{", in lockstep with joint_commands" if settings.lockstep else ""}'
            f'{self._serial_text()}')

    def _open_serial_line(self) -> 'SerialBridge':
        # The real driver_node talks to the simulated board through a pty
        # (snake_sim.hil.serial_bridge); the board runs on sim time, the physics' own.
        from snake_driver.boards import SimulatedBoard
        from snake_driver.calibration import default_calibration_path, load_calibration
        from snake_driver.node_settings import DEFAULT_CALIBRATIONS
        from snake_sim.hil.serial_bridge import SerialBridge
        settings = self._settings
        if settings.lockstep or not settings.real_time:
            raise ValueError('serial_port needs real_time = true and lockstep = false (the '
                             'driver runs on the wall clock)')
        protocol = settings.serial_protocol
        path = settings.serial_calibration_file or \
            default_calibration_path(DEFAULT_CALIBRATIONS[protocol])
        cal = load_calibration(path, self._names)
        board = SimulatedBoard(protocol, cal, baud=settings.serial_baud or None)
        self._serial_index = [self._index[n] for n in cal.names]
        return SerialBridge(board, settings.serial_port, self._board_time_s)

    def _board_time_s(self):
        # The board runs on the steady wall clock, as the driver does (seconds since start):
        # it never jumps back. The physics reads it at the wall instant of its own sim time,
        # which runs ahead when the simulation drops a backlog it cannot catch up with (the
        # servos then catch up with the board, as after a stall).
        return (self._wall.now() - self._wall0).nanoseconds * 1e-9

    def _serial_text(self):
        if self._bridge is None:
            return ''
        b = self._bridge.board
        return (f', servos from a simulated {b.protocol} board at {b.board.baud} bit/s on '
                f'{self._bridge.path}')

    def _apply_serial(self, bridge: 'SerialBridge') -> None:
        targets = bridge.joint_targets(self.sim.time_s - self._sim_at_wall0)
        pos = np.full(len(self._names), math.nan)
        pos[self._serial_index] = targets
        self.sim.set_servo_targets(pos)

    # Parameters -------------------------------------------------------------------------
    def _check_settings(self, values: dict[str, typing.Any]) -> SimNodeSettings:
        # A candidate set ({parameter name: value}, ParameterFlow): the whole settings object
        # (ValueError names the field), and what the running node cannot switch.
        settings = SimNodeSettings(**self._fields.values(SimNodeSettings, values))
        if self._settings.lockstep and not settings.publish_clock:
            raise ValueError('publish_clock must stay true in lockstep')
        if self._bridge is not None and not settings.real_time:
            raise ValueError('real_time must stay true behind a serial line (serial_port)')
        return settings

    def _apply_parameters(self, settings: SimNodeSettings, names: set[str]) -> None:
        old, self._settings = self._settings, settings
        if settings.real_time != old.real_time:
            # Real time follows the wall clock from here.
            self._wall0 = self._wall.now()
            self._sim_at_wall0 = self.sim.time_s
            self._node_at_wall0 = self._now_s()
        self._follower.extrapolation_s = settings.command_extrapolation_s
        if 'diagnostics_rate_hz' in names:
            self._diag_timer.cancel()
            self.destroy_timer(self._diag_timer)
            self._diag_timer = self.create_timer(1.0 / settings.diagnostics_rate_hz,
                                                 self._diag_guarded, clock=self._wall)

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
        # It arrives now: ahead of its stamp when the gait sends by the board's lead.
        self._follower.command(t_cmd, pos, vel, cmd.keys, now_s=self.sim.time_s)
        self._cmd_arrival = self._now_s()
        self._received += 1
        if self._holding:
            self.get_logger().info('joint_commands again: following them')
        self._holding = False
        self._apply_command()
        if self._settings.lockstep:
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
        if self._settings.publish_clock:
            age = self.sim.time_s - stamp_s
        elif self._settings.real_time:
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
        bad = [k for k in ('phase', 'omega', 'alpha') if not math.isfinite(values[k])]
        if bad:   # one NaN phase made the whole report.json unwritable
            self.get_logger().warning(
                f'gait/state ignored for the report: {", ".join(bad)} not finite',
                throttle_duration_sec=5.0)
            return
        t = (msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 if self._settings.publish_clock
             else self.sim.time_s)
        if self._gait_reports and t < self._gait_reports[-1][0]:
            return
        self._gait_reports.append((t, values['phase'], values['omega'], values['alpha'],
                                   values.get('gamma', math.nan),
                                   values.get('correction', math.nan)))

    def _check_timeout(self):
        timeout_s = self._settings.command_timeout_s
        if self._holding or not self._follower.active or timeout_s <= 0.0:
            return
        if self._now_s() - self._cmd_arrival > timeout_s:
            self._holding = True
            self._last_cmd = None
            self.sim.hold_pose()
            self._follower.hold(self.sim.joint_positions)
            self.get_logger().warning(f'no joint_commands for {timeout_s:g} s: holding '
                                      'the pose')

    # Stepping ---------------------------------------------------------------------------
    def _tick(self):
        if self._finished:
            return
        self._check_timeout()
        if self._settings.lockstep:
            self._tick_lockstep()
            return
        dt = self.sim_params.dt_s
        if self._settings.real_time:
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
            if self._bridge is not None and steps:
                # Every byte the driver wrote up to now is on the board before the physics
                # steps up to now (the bridge's thread may not have had the interpreter).
                self._bridge.pump()
        else:
            steps = max(1, int(round(FAST_BATCH_S / dt)))
        for _ in range(steps):
            self._physics_step()
            if self._finished:
                break

    def _physics_step(self):
        if self._bridge is not None:
            self._apply_serial(self._bridge)
        elif self._follower.active:
            self._apply_command()
        self.sim.step()
        recorder = self._recorder
        if recorder is not None and self.sim.time_s + 1e-9 >= self._settings.report_warmup_s:
            recorder.record(self.sim)
        self._publish_due()
        if 0.0 < self._settings.run_duration_s <= self.sim.time_s + 1e-9:
            self._finish()

    def _finish(self):
        # The run is over: stop stepping (the servos hold), write the report once.
        self._finished = True
        self.get_logger().info(f'run_duration_s = {self._settings.run_duration_s:g} s of sim time '
                               'reached: the simulation stops')
        self._write_report_once()

    def _write_report_once(self):
        if self._report is not None or self._recorder is None:
            return
        try:
            self._report = self.write_report() or {}
        except (OSError, ValueError) as e:
            self._report = {}
            self.get_logger().error(f'report_path {self._settings.report_path!r}: not '
                                    f'written: {e}')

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
        if self._clock_timer is not None:     # it is, in lockstep (the only caller)
            self._clock_timer.reset()

    def _on_clock_timer(self):
        if self._clock_timer is not None:     # it is: this is its callback
            self._clock_timer.cancel()
        if self._lock.clock_pending:
            self._publish_clock_msg()

    def _publish_clock_msg(self):
        self._lock.clock_pending = False
        self._lock.last_clock_wall_s = self._wall.now().nanoseconds * 1e-9
        self._pub_clock.publish(ClockMsg(clock=time_msg(self._types, self._lock.clock_ns)))

    def _stamp_ns(self):
        if self._settings.publish_clock:
            return int(round(self.sim.time_s * 1e9))
        return self.get_clock().now().nanoseconds

    def _publish_due(self):
        t = self.sim.time_s
        stamp = None
        if self._settings.publish_clock and not self._settings.lockstep:
            stamp = self._stamp_ns()
            self._pub_clock.publish(ClockMsg(clock=time_msg(self._types, stamp)))
        for sample in self._imu.update(t, self.sim.imu):
            self._publish_imu(sample)
        due_state = t + 1e-9 >= self._next['state']
        due_cam = self._settings.camera_enabled and t + 1e-9 >= self._next['camera']
        if not (due_state or due_cam):
            return
        stamp = self._stamp_ns() if stamp is None else stamp
        if due_state:
            self._next['state'] = advance(self._next['state'],
                                          1.0 / self._settings.state_rate_hz, t)
            self._publish_state(stamp)
        if due_cam:
            self._next['camera'] = advance(self._next['camera'],
                                           1.0 / self.sim_params.camera_rate_hz, t)
            self._publish_camera(stamp)

    # Output (snake_sim.messages builds every message; the bag writer shares it) -----------
    def _publish_state(self, stamp):
        state = messages.StateSample.of(self.sim)
        for pub, msg in zip((self._pub_js, self._pub_odom, self._pub_body),
                            messages.state_messages(self._types, stamp, state)):
            pub.publish(msg)
        if self._pub_tf is not None:
            # One TFMessage of both transforms, as the bag has it.
            self._pub_tf.sendTransform(messages.tf_transforms(self._types, stamp, state,
                                                              self._chain))

    def _publish_imu(self, sample):
        # Stamped with when the sample was taken (a driver's stamp), not when it is sent.
        if self._settings.publish_clock:
            stamp = int(round(sample.t_s * 1e9))
        elif self._settings.real_time:
            stamp = int(round(self._node_time_of(sample.t_s) * 1e9))
        else:
            late_ns = int(round((self.sim.time_s - sample.t_s) * 1e9))
            stamp = self.get_clock().now().nanoseconds - late_ns
        self._pub_imu.publish(messages.imu_message(self._types, stamp, sample, self._imu))

    def _publish_camera(self, stamp):
        img, info = messages.camera_messages(self._types, stamp, self.sim.render_camera(),
                                             self.sim_params)
        self._pub_img.publish(img)
        self._pub_info.publish(info)

    def _publish_diagnostics(self):
        now = self._wall.now()
        wall0, sim0 = self._last_diag
        wall = (now - wall0).nanoseconds * 1e-9
        rtf = (self.sim.time_s - sim0) / wall if wall > 0 else 0.0
        self._last_diag = (now, self.sim.time_s)
        level, message = 'ok', 'running'
        if self._holding:
            level, message = 'warn', 'no joint_commands: holding the pose'
        elif self._settings.real_time and self._behind_s > 0.0:
            level, message = 'warn', 'slower than real time'
        age = None if self._cmd_arrival is None else self._now_s() - self._cmd_arrival
        values = {
            'sim_time_s': f'{self.sim.time_s:.3f}', 'real_time_factor': f'{rtf:.2f}',
            'physics_steps': str(self.sim.step_count),
            'commands_received': str(self._received), 'commands_rejected': str(self._rejected),
            'command_age_s': 'none' if age is None else f'{age:.3f}',
            'dropped_backlog_s': f'{self._behind_s:.3f}',
        }
        if self._bridge is not None:
            values['serial_bytes_in'] = str(self._bridge.bytes_in)
            values['serial_bytes_out'] = str(self._bridge.bytes_out)
        stamp = time_msg(self._types, self._stamp_ns())
        self._pub_diag.publish(diagnostic_array(stamp, self.get_name(), 'simulation',
                                                'pybullet', level, message, values))

    def write_report(self):
        """Write report.json (snake-sim's metrics of the recorded ground truth); return it."""
        if self._recorder is None or self._recorder.n < 2:
            return None
        sp = self.sim_params
        if self._gait_reports:
            self._recorder.set_gait(*zip(*self._gait_reports))
        series = self._recorder.series(sp)
        wall = (self._wall.now() - self._wall0).nanoseconds * 1e-9
        settings = self._settings
        lockstep = settings.lockstep
        report = sim_node_report(series, sp, settings.report_warmup_s, {
            'source': 'sim_node', 'lockstep': lockstep,
            'real_time': settings.real_time, 'sim_time_s': self.sim.time_s,
            'wall_time_s': wall, 'physics_steps': self.sim.step_count,
            'commands_received': self._received, 'commands_rejected': self._rejected,
            # Real time: sim time skipped because the physics fell behind the wall clock by
            # more than MAX_BACKLOG_S (the servos then jump to the board's targets): a run
            # with any is not the real-time path it stands for.
            'dropped_backlog_s': self._behind_s,
            'gait_reports': len(self._gait_reports),
            'command_extrapolation_s': settings.command_extrapolation_s,
            'lockstep_periods': self._lock.periods if lockstep else None,
            'lockstep_period_s': self._lock.period_ns * 1e-9 if lockstep else None,
            'lockstep_late_commands': self._lock.late if lockstep else None})
        write_json(settings.report_path, report)

        self.get_logger().info(f'report written to {settings.report_path}')
        return report

    def destroy_node(self):
        """Write the report (if asked for), close the simulation, then destroy the node."""
        bridge = getattr(self, '_bridge', None)
        if bridge is not None:
            bridge.close()
            self._bridge = None
        if getattr(self, 'sim', None) is not None:
            self._write_report_once()
            self.sim.close()
            del self.sim      # closed: a second destroy_node finds none
        return super().destroy_node()


class _TfPublisher:
    """tf2_ros.TransformBroadcaster's sendTransform on a plain /tf publisher (no tf2_ros)."""

    def __init__(self, node):
        self._pub = node.create_publisher(TFMessage, '/tf', QoSProfile(depth=100))

    def sendTransform(self, transforms):  # noqa: N802 - tf2_ros' name
        self._pub.publish(TFMessage(transforms=list(transforms)))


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
    out: dict[str, typing.Any] = {'schema': SCHEMA}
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
