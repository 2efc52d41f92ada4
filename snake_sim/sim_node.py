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
node's rules (pacing, the time mapping, command following, the timeout, what is due at each
physics step, the report) are snake_sim.physics.loop.SimLoop's, the physics is
snake_sim.physics.sim.SnakeSim's, the messages are built by snake_sim.messages (which the
bag writer shares); this node only declares, unpacks, calls and publishes.

Time: the stepping timer runs on the steady (wall) clock, so the node works whether or not
anything publishes /clock. With real_time the simulation follows the wall clock; without,
it runs as fast as it can. Message stamps are simulation time when publish_clock is true
(the simulation is the clock), the node clock otherwise.
"""

import typing

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile
from rclpy.qos import ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState

from snake_common.callback_guard import CallbackGuard
from snake_common.diagnostics import diagnostic_array
from snake_common.node_support import FieldParameters, ParameterFlow, run_node
from snake_gait.messages import rclpy_types, time_msg
from snake_sim import messages
from snake_sim.physics import loop as sim_loop
from snake_sim.physics.loop import Clocks, GaitPresence, Outputs, SimLoop, TICK_S
from snake_sim.physics.params import SimNodeSettings, SimParams
from std_msgs.msg import Float64MultiArray

if typing.TYPE_CHECKING:
    from snake_gait.loop import LogLine

try:  # tf2_msgs is a ROS package, not on PyPI: TF is skipped (with a warning) without it
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None
try:  # a ROS install has tf2_ros; PyPI's rclpy does not
    from tf2_ros import TransformBroadcaster
except ImportError:  # pragma: no cover - depends on the install
    TransformBroadcaster = None

# The loop's figure, under the name the node's tests have used.
MAX_BACKLOG_S = sim_loop.MAX_BACKLOG_S


class SimNode(Node):
    """The simulated snake: joint_commands in, what the robot's sensors would say out."""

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
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        # The rules (pacing, time, command following, what is due, the report) are the
        # loop's (snake_sim.physics.loop); it owns the simulation and reads both clocks.
        self._loop = SimLoop(self.sim_params, self._settings,
                             Clocks(lambda: self._wall.now().nanoseconds,
                                    lambda: self.get_clock().now().nanoseconds))
        self._loop.on_step = self._emit     # each physics step's messages as it is made
        ParameterFlow(self, self._fields, self._check_settings, self._apply_parameters)

        settings = self._settings
        self._types = rclpy_types()
        self._chain = messages.ros_chain(self.sim_params)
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
        timing = self._loop.actuation_timing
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
            self._loop.open_serial_line()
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
        self.get_logger().info(self._loop.start_text())

    # The loop's state under the names the node's tests read (and set) it by.
    sim = property(lambda self: self._loop.sim)
    _lock = property(lambda self: self._loop.lock)
    _follower = property(lambda self: self._loop.follower)
    _finished = property(lambda self: self._loop.finished)
    _received = property(lambda self: self._loop.received)
    _rejected = property(lambda self: self._loop.rejected)
    _behind_s = property(lambda self: self._loop.behind_s)

    @property
    def _wall0(self):
        return Time(nanoseconds=self._loop.wall0_ns, clock_type=ClockType.STEADY_TIME)

    @_wall0.setter
    def _wall0(self, t):
        self._loop.wall0_ns = t.nanoseconds

    @property
    def _sim_at_wall0(self):
        return self._loop.sim_at_wall0_s

    @_sim_at_wall0.setter
    def _sim_at_wall0(self, t_s):
        self._loop.sim_at_wall0_s = t_s

    # Parameters -------------------------------------------------------------------------
    def _check_settings(self, values: dict[str, typing.Any]) -> SimNodeSettings:
        # A candidate set ({parameter name: value}, ParameterFlow): the whole settings object
        # (ValueError names the field), and what the running node cannot switch.
        settings = SimNodeSettings(**self._fields.values(SimNodeSettings, values))
        self._loop.check_settings(settings)
        return settings

    def _apply_parameters(self, settings: SimNodeSettings, names: set[str]) -> None:
        self._settings = settings
        self._loop.set_settings(settings)
        if 'diagnostics_rate_hz' in names:
            self._diag_timer.cancel()
            self.destroy_timer(self._diag_timer)
            self._diag_timer = self.create_timer(1.0 / settings.diagnostics_rate_hz,
                                                 self._diag_guarded, clock=self._wall)

    # Input ------------------------------------------------------------------------------
    def _on_command(self, msg):
        s = msg.header.stamp
        self._emit(self._loop.command(msg.name, msg.position, msg.velocity, s.sec, s.nanosec))

    def _on_gait_state(self, msg):
        s = msg.header.stamp
        self._log(self._loop.gait_state(msg.name, msg.position, s.sec, s.nanosec))

    # Stepping ---------------------------------------------------------------------------
    def _tick(self):
        gait = None
        if self._loop.awaiting_gait:   # lockstep waits for the gait's topics to match
            gait = GaitPresence(
                self.count_publishers(self.resolve_topic_name('joint_commands')),
                self._pub_clock.get_subscription_count(),
                self._pub_imu.get_subscription_count())
        self._emit(self._loop.tick(gait))

    def _on_clock_timer(self):
        if self._clock_timer is not None:     # it is: this is its callback
            self._clock_timer.cancel()
        self._emit(self._loop.clock_timer())

    # Output (snake_sim.messages builds every message; the bag writer shares it) -----------
    def _log(self, lines: 'typing.Iterable[LogLine]'):
        logger = self.get_logger()
        for level, text in lines:
            if level == 'info':      # rclpy wants one severity per call site
                logger.info(text)
            elif level == 'error':
                logger.error(text)
            else:
                logger.warning(text)

    def _emit(self, out: Outputs):
        t = self._types
        for kind, stamp, data in out.publications:
            if kind == sim_loop.CLOCK:
                self._pub_clock.publish(ClockMsg(clock=time_msg(t, stamp)))
            elif kind == sim_loop.IMU:
                # Stamped with when the sample was taken (a driver's stamp), not when sent.
                self._pub_imu.publish(messages.imu_message(t, stamp, data, self._loop.imu))
            elif kind == sim_loop.STATE:
                for pub, msg in zip((self._pub_js, self._pub_odom, self._pub_body),
                                    messages.state_messages(t, stamp, data)):
                    pub.publish(msg)
                if self._pub_tf is not None:
                    # One TFMessage of both transforms, as the bag has it.
                    self._pub_tf.sendTransform(messages.tf_transforms(t, stamp, data,
                                                                      self._chain))
            else:
                img, info = messages.camera_messages(t, stamp, data, self.sim_params)
                self._pub_img.publish(img)
                self._pub_info.publish(info)
        self._log(out.log)
        if out.clock_after_gap and self._clock_timer is not None:   # it is, in lockstep
            self._clock_timer.reset()

    def _publish_diagnostics(self):
        level, message, values, stamp = self._loop.diagnostics()
        self._pub_diag.publish(diagnostic_array(time_msg(self._types, stamp), self.get_name(),
                                                'simulation', 'pybullet', level, message,
                                                values))

    def write_report(self):
        """Write report.json (snake-sim's metrics of the recorded ground truth); return it."""
        report, log = self._loop.write_report()
        self._log(log)
        return report

    def destroy_node(self):
        """Write the report (if asked for), close the simulation, then destroy the node."""
        loop = getattr(self, '_loop', None)
        if loop is not None:
            del self._loop        # closed: a second destroy_node finds none
            self._log(loop.close())
        return super().destroy_node()


class _TfPublisher:
    """tf2_ros.TransformBroadcaster's sendTransform on a plain /tf publisher (no tf2_ros)."""

    def __init__(self, node):
        self._pub = node.create_publisher(TFMessage, '/tf', QoSProfile(depth=100))

    def sendTransform(self, transforms):  # noqa: N802 - tf2_ros' name
        self._pub.publish(TFMessage(transforms=list(transforms)))


def main(args=None):
    """Run sim_node; returns 1 (one fatal line naming it) on an invalid parameter."""
    return run_node(SimNode, 'sim_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
