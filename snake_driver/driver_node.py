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
sends its commands ahead by the lead). All serial I/O happens on the link's own thread
(snake_driver.link); callbacks here only convert and hand over the newest targets.

A lifecycle (managed) node: configure loads the calibration and opens the port (the
servos hold neutral), activate forwards joint_commands, deactivate eases to neutral and
ignores joint_commands, cleanup (and shutdown) applies on_shutdown and closes the port.
Without autostart (the default) a bare `ros2 run` waits unconfigured: the port stays closed
and nothing reaches the servos until `ros2 lifecycle set` configures and activates it. With
autostart:=true it configures and activates itself at start, so the servos follow
joint_commands at once; robot.launch.py starts it with autostart false and drives the
transitions itself, like `ros2 lifecycle set`. See docs/driver.md for parameters, faults,
the lifecycle and calibration.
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
from snake_common.joints import joint_names
from snake_common.node_support import FieldParameters, guard_lifecycle_transitions
from snake_common.node_support import ParameterFlow, run_node
from snake_driver.actuation import actuation_timing, ActuationChain, servo_chain
from snake_driver.calibration import Calibration, check_fits_protocol
from snake_driver.calibration import default_calibration_path, load_calibration
from snake_driver.commands import RateMeter
from snake_driver.link import LinkConfig, ServoLink
from snake_driver.node_settings import DEFAULT_CALIBRATIONS, DriverSettings
from snake_driver.protocols import maestro_error_text, make_protocol, Protocol
from snake_driver.servos import profile as servo_profile
from snake_gait.commands import CommandWatchdog, JointCommandRejected, parse_joint_targets
from std_msgs.msg import Float64MultiArray


class ConfigError(ValueError):
    """A configuration the driver refuses to start with; the message names the key."""


class DriverNode(LifecycleNode):
    """Drives the snake's servos through a serial servo controller (a lifecycle node)."""

    # What configure (_setup) sets up for the callbacks, which exist from then to cleanup.
    _protocol: Protocol
    _cal: Calibration
    _chain: ActuationChain
    _names: list[str]
    _index: dict[str, int]
    _angles: list[float]
    _watchdog: CommandWatchdog
    _rate: RateMeter
    _rate_warned: bool
    _clamp_warned: set[str]
    _mode: str
    _inactive_since: float
    _following: bool
    _stamp_warned: bool

    def __init__(self, **kwargs):
        """Declare parameters; with autostart configure and activate (ConfigError if bad)."""
        super().__init__('driver_node', **kwargs)
        guard_lifecycle_transitions(self)    # an invalid transition is refused, not fatal
        self._link: ServoLink | None = None
        self._active = False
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
                self._calibration(self._settings)
            except (ValueError, ParameterException) as e:
                raise ConfigError(str(e)) from None
            name = self.get_fully_qualified_name()
            self.get_logger().info(
                f'unconfigured, port closed, servos untouched (autostart false): `ros2 '
                f'lifecycle set {name} configure`, then `activate`; or start it with '
                '-p autostart:=true')

    @property
    def _up(self) -> ServoLink:
        # The link from configure to cleanup. Every callback and transition that uses it
        # exists only in between: _teardown destroys them before it lets the link go.
        if self._link is None:
            raise RuntimeError('driver_node is not configured: no link')
        return self._link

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
        self._active = True
        self._mode = 'waiting'
        self._watchdog = CommandWatchdog(self._settings.command_timeout_s)
        self.get_logger().info('active: forwarding joint_commands')
        return super().on_activate(state)

    def on_deactivate(self, state):
        """Ignore joint_commands and ease the servos to neutral at ease_speed_rad_s."""
        self._active = False
        self._mode = 'inactive'
        self._inactive_since = self._now_s()
        self._ease_to_neutral()
        self._angles = [0.0] * len(self._angles)
        self.get_logger().info('inactive: easing to neutral, joint_commands ignored')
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

    def _calibration(self, settings: DriverSettings) -> tuple[Protocol, Calibration, str]:
        # The protocol and the calibration it drives (ValueError naming the file or key).
        protocol_name = settings.protocol
        protocol = make_protocol(protocol_name, settings.maestro_device_number,
                                 settings.maestro_set_multiple)
        path = settings.calibration_file or \
            default_calibration_path(DEFAULT_CALIBRATIONS[protocol_name])
        cal = load_calibration(path, joint_names(settings.n_segments))
        check_fits_protocol(cal, protocol.channel_range, protocol.pulse_range_us, protocol_name)
        return protocol, cal, path

    def _setup(self):
        settings = self._settings
        names = joint_names(settings.n_segments)
        protocol_name = settings.protocol
        self._protocol, self._cal, path = self._calibration(settings)
        config = LinkConfig(
            port=settings.port, baud=settings.baud, frame_rate_hz=settings.frame_rate_hz,
            readback=settings.readback, query_rate_hz=settings.query_rate_hz,
            reply_timeout_s=settings.reply_timeout_s,
            min_backoff_s=settings.reconnect_min_backoff_s,
            max_backoff_s=settings.reconnect_max_backoff_s)
        self._names = names
        self._index = self._cal.index()
        self._angles = [0.0] * len(names)
        self._watchdog = CommandWatchdog(settings.command_timeout_s)
        self._rate = RateMeter()
        self._rate_warned = False
        self._clamp_warned = set()
        self._mode = 'waiting'
        # The link and the stamped commands it follows (on its clock): one chain for the
        # robot and the simulation (snake_driver.actuation.servo_chain).
        servo = None if settings.servo_class == 'none' else servo_profile(settings.servo_class)
        s, self._chain = servo_chain(self._protocol, self._cal, config,
                                     settings.command_extrapolation_s, servo=servo)
        self._link = s
        self._following = False
        self._stamp_warned = False
        self.get_logger().info(
            f'{protocol_name} on {config.port} at {config.baud} baud, calibration {path}: '
            f'{s.bytes_per_frame} bytes a frame for {len(names)} servos, the line carries at '
            f'most {s.frame_rate_limit_hz:.1f} frames/s; sending at '
            f'{1.0 / s.frame_period_s:.1f} Hz with a {s.move_time_ms} ms move time')
        if s.frame_period_s > 1.0 / settings.frame_rate_hz * 1.0001:
            self.get_logger().warning(
                f'frame_rate_hz = {settings.frame_rate_hz:g} is more than the line carries '
                f'at {config.baud} baud: sending at {1.0 / s.frame_period_s:.1f} Hz')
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
            data=list(actuation_timing(self._link))))
        # Absolute, as diagnostic_aggregator expects (diagnostic_updater's topic).
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        s.start()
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
        self._mode = 'inactive'
        self._inactive_since = self._now_s()

    # ---------------------------------------------------------------- parameters

    def _settings_from(self, values=None) -> DriverSettings:
        # values: a candidate set ({parameter name: value}, ParameterFlow), else the
        # parameters as they are. The whole object is checked: ValueError names the field.
        return DriverSettings(**self._fields.values(DriverSettings, values))

    def _apply_settings(self, settings: DriverSettings, names: set[str]) -> None:
        self._settings = settings
        if getattr(self, '_watchdog', None) is not None:
            self._watchdog.timeout_s = settings.command_timeout_s
        link, chain = getattr(self, '_link', None), getattr(self, '_chain', None)
        if link is not None and chain is not None:
            # Live, as documented: past the frames' lead (servo_chain's rule), at once.
            chain.extrapolation_s = settings.command_extrapolation_s + max(link.lead_s)

    # ---------------------------------------------------------------- callbacks

    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_command(self, msg):
        if not self._active:
            # Not in the moment between configure and activate of a launch file.
            if self._now_s() - self._inactive_since > 1.0:
                self.get_logger().warning('inactive (lifecycle): joint_commands ignored; '
                                          'activate to drive the servos',
                                          throttle_duration_sec=5.0)
            return
        try:
            cmd = parse_joint_targets(msg.name, msg.position, msg.velocity, self._index)
        except JointCommandRejected as e:
            self.get_logger().warning(f'joint_commands ignored, targets held: {e}',
                                      throttle_duration_sec=2.0)
            return
        now = self._now_s()
        self._watchdog.feed(now)
        self._rate.tick(now)
        for i, a in zip(cmd.keys, cmd.positions):
            self._angles[i] = a
        for j, a in zip(self._cal.joints, self._angles):
            lo, hi = j.angle_limits_rad()
            if not lo - 1e-9 <= a <= hi + 1e-9 and j.name not in self._clamp_warned:
                self._clamp_warned.add(j.name)
                self.get_logger().warning(
                    f'{j.name} = {a:.3f} rad is outside its pulse limits '
                    f'[{j.min_us:g}, {j.max_us:g}] us ({lo:.3f} .. {hi:.3f} rad): clamped')
        self._chain.command(self._link_time_of(msg.header.stamp, now), cmd.positions,
                            cmd.velocities, index=cmd.keys)
        if not self._following:
            self._up.follow(self._chain.pulses_at)
            self._following = True
        self._mode = 'active'
        self._check_rate()

    def _link_time_of(self, stamp, now_s):
        """Return a command's stamp on the link's clock (time.monotonic)."""
        mono = time.monotonic()
        stamp_s = stamp.sec + stamp.nanosec * 1e-9
        if stamp_s == 0.0 or abs(stamp_s - now_s) > 1.0:
            if stamp_s != 0.0 and not self._stamp_warned:
                self._stamp_warned = True
                self.get_logger().warning(
                    f"joint_commands stamped {stamp_s - now_s:+.3f} s from this node's clock "
                    '(use_sim_time set on one node but not the other?): taking each command '
                    'as of its arrival (said once)')
            return mono
        return stamp_s - now_s + mono

    def _check_rate(self):
        s = self._up
        link_hz = 1.0 / s.frame_period_s
        if not self._rate_warned and self._rate.count >= 20 and \
                self._rate.rate_hz > 1.05 * link_hz:
            self._rate_warned = True
            self.get_logger().warning(
                f'joint_commands arrive at {self._rate.rate_hz:.0f} Hz but the driver sends '
                f'{link_hz:.1f} frames/s (frame_rate_hz = {self._settings.frame_rate_hz:g}; the '
                f'line carries at most {s.frame_rate_limit_hz:.1f} frames/s of '
                f'{s.bytes_per_frame} bytes at {s.config.baud} baud): sending the newest '
                'command each frame (said once)')

    def _tick(self):
        self._log_link_events(self._up)
        now = self._now_s()
        if self._active and self._watchdog.expired(now):
            if self._settings.on_timeout == 'neutral':
                self._mode = 'timeout_neutral'
                self._ease_to_neutral()
                self._angles = [0.0] * len(self._angles)
                action = 'easing to neutral'
            else:
                self._mode = 'timeout_hold'
                action = 'holding the last targets'
            self.get_logger().warning(
                f'no joint_commands for {self._watchdog.timeout_s:g} s: {action}')
        self._publish_states()

    def _log_link_events(self, link):
        # One call site per severity: rclpy refuses a call site that changes severity.
        log = self.get_logger()
        for level, text in link.drain_events():
            if level == 'info':
                log.info(text)
            elif level == 'warn':
                log.warning(text)
            else:
                log.error(text)

    def _ease_to_neutral(self):
        """Leave the commands: ease every servo to neutral at ease_speed_rad_s."""
        self._following = False
        self._up.submit(self._cal.neutral_pulses(), self._ease_speeds())

    def _ease_speeds(self):
        v = self._settings.ease_speed_rad_s
        return [v * j.us_per_rad for j in self._cal.joints]

    def _publish_states(self):
        link = self._up
        s = link.status()
        if not s.link_up:
            return  # nothing is acknowledged while the link is down
        use_readback = link.config.readback and self._protocol.has_readback and \
            s.readback_age_s < max(0.5, 3.0 / max(link.config.query_rate_hz, 1e-3))
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = list(self._names)
        pos = []
        for i, j in enumerate(self._cal.joints):
            p = s.readback_pulses[i] if use_readback and s.readback_pulses[i] else \
                s.sent_pulses[i]
            pos.append(j.angle_rad(p) if p else float('nan'))
        msg.position = pos
        self._pub_states.publish(msg)

    def _diagnostics(self):
        link = self._up
        s = link.status()
        if not s.link_up:
            level = 'error'
            message = f'link down: {s.last_error}' if s.last_error else 'link down'
        elif s.last_error or self._mode.startswith('timeout'):
            level = 'warn'
            message = 'link up; ' + (s.last_error or self._mode.replace('_', ' '))
        elif not self._active:
            level, message = 'ok', 'link up; inactive (lifecycle): holding neutral'
        else:
            level, message = 'ok', 'link up'
        age = self._watchdog.age_s(self._now_s())
        values = [
            ('link', 'up' if s.link_up else 'down'),
            ('state', s.state),
            ('protocol', self._protocol.name),
            ('port', link.config.port),
            ('baud', link.config.baud),
            ('frame_rate_hz', f'{s.frame_rate_hz:.1f}'),
            ('frame_rate_target_hz', f'{1.0 / s.frame_period_s:.1f}'),
            ('frame_rate_limit_hz', f'{s.frame_rate_limit_hz:.1f}'),
            ('bytes_per_frame', s.bytes_per_frame),
            ('move_time_ms', link.move_time_ms),
            ('tx_bytes_per_s', f'{s.tx_bytes_per_s:.0f}'),
            ('frames_sent', s.frames_sent),
            ('bytes_sent', s.bytes_sent),
            ('bytes_received', s.bytes_received),
            ('errors', s.errors),
            ('missed_replies', s.missed_replies),
            ('reconnects', s.reconnects),
            ('resets_detected', s.resets_detected),
            ('speed_limited_frames', s.speed_limited_frames),
            ('last_error', s.last_error),
            ('lifecycle', 'active' if self._active else 'inactive'),
            ('command_state', self._mode),
            ('command_age_s', 'none' if age is None else f'{age:.2f}'),
            ('command_rate_hz', f'{self._rate.rate_hz:.1f}'),
            ('readback', 'on' if link.config.readback and self._protocol.has_readback
             else 'off'),
            ('readback_age_s', f'{s.readback_age_s:.2f}'),
        ]
        if s.firmware:
            values.append(('firmware', s.firmware))
        if s.controller_errors is not None:
            values.append(('controller_errors', maestro_error_text(s.controller_errors)))
        if s.battery_mv is not None:
            values.append(('battery_mv', s.battery_mv))
        self._pub_diag.publish(diagnostic_array(
            self.get_clock().now().to_msg(), self.get_name(), 'servo link',
            f'{self._protocol.name}@{link.config.port}', level, message, values))

    # ---------------------------------------------------------------- shutdown

    def _teardown(self):
        """Ease to neutral (and stop the pulses if on_shutdown is release), close the port."""
        self._active = False
        for destroy, entity in self._entities:
            destroy(entity)
        self._entities = []
        link = getattr(self, '_link', None)
        if link is not None:
            self._link = None
            release = self._settings.on_shutdown == 'release'
            timeout_s = self._settings.shutdown_timeout_s
            link.submit(self._cal.neutral_pulses(), self._ease_speeds())
            if not link.shutdown(release=release, timeout_s=timeout_s):
                self.get_logger().warning('shutdown: the servos did not reach neutral in '
                                          f'{timeout_s:g} s')
            if release and not self._protocol.has_release:
                self.get_logger().warning(f'on_shutdown = release: {self._protocol.name} '
                                          'cannot stop the pulses; left at neutral')
            self._log_link_events(link)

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
