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
driver_node's loop without ROS: joint_commands, the watchdog, joint_states and diagnostics.

DriverLoop is configured only by DriverSettings (with the protocol and calibration they name,
driver_calibration) and driven with plain values and times: now_s on the node clock and
mono_s on the link's clock (time.monotonic, unless a clock is injected). It owns the link
(snake_driver.link.ServoLink) and the actuation chain it follows (servo_chain). The node calls
start once configured, activate / deactivate on its lifecycle transitions, command for each
joint_commands message (its names, positions, velocities and stamp), tick at
joint_states_rate_hz, diagnostics at diagnostics_rate_hz and shutdown at cleanup. Each call
returns the log lines (snake_gait.loop.LogLine, already throttled here on mono_s, the wall
clock rclpy's throttle used) that the node writes; tick also returns the joint_states
positions (None: publish nothing). driver_node unpacks messages into these calls and packs
what they return.
"""

import typing

from snake_common.joints import joint_names
from snake_driver.actuation import ActuationChain, servo_chain
from snake_driver.calibration import Calibration, check_fits_protocol
from snake_driver.calibration import default_calibration_path, load_calibration
from snake_driver.commands import RateMeter
from snake_driver.link import LinkConfig, ServoLink
from snake_driver.node_settings import DEFAULT_CALIBRATIONS, DriverSettings
from snake_driver.protocols import maestro_error_text, make_protocol, Protocol
from snake_driver.servos import profile as servo_profile
from snake_gait.commands import CommandWatchdog, JointCommandRejected, parse_joint_targets
from snake_gait.loop import LogLine

INACTIVE_WARN_PERIOD_S = 5.0    # one 'inactive: joint_commands ignored' in this long
REJECTED_WARN_PERIOD_S = 2.0    # one 'joint_commands ignored' in this long
INACTIVE_GRACE_S = 1.0          # commands this soon after deactivate/configure: no warning


class DriverTick(typing.NamedTuple):
    """
    What one tick gives the node: the lines to log and the joint_states positions.

    positions: one angle (rad) per joint in the calibration's order (NaN where nothing is
    known), the read-back where it is fresh, else what was sent; None while the link is down
    (nothing is acknowledged: publish nothing).
    """

    log: tuple[LogLine, ...] = ()
    positions: tuple[float, ...] | None = None


def driver_calibration(settings: DriverSettings) -> tuple[Protocol, Calibration, str]:
    """Return the protocol, the calibration it drives and its path (ValueError naming it)."""
    protocol_name = settings.protocol
    protocol = make_protocol(protocol_name, settings.maestro_device_number,
                             settings.maestro_set_multiple)
    path = settings.calibration_file or \
        default_calibration_path(DEFAULT_CALIBRATIONS[protocol_name])
    cal = load_calibration(path, joint_names(settings.n_segments))
    check_fits_protocol(cal, protocol.channel_range, protocol.pulse_range_us, protocol_name)
    return protocol, cal, path


def link_config(settings: DriverSettings) -> LinkConfig:
    """Return the LinkConfig of DriverSettings (the link's part of them)."""
    return LinkConfig(
        port=settings.port, baud=settings.baud, frame_rate_hz=settings.frame_rate_hz,
        readback=settings.readback, query_rate_hz=settings.query_rate_hz,
        reply_timeout_s=settings.reply_timeout_s,
        min_backoff_s=settings.reconnect_min_backoff_s,
        max_backoff_s=settings.reconnect_max_backoff_s)


class DriverLoop:
    """
    driver_node's rules on plain values, around the link to the controller.

    settings: driver_node's DriverSettings; protocol, calibration, calibration_path: what
    driver_calibration(settings) returns. serial_factory and clock go to the link (tests:
    a fake port, a driven clock; default serial.Serial and time.monotonic). The link is
    built (not started: start does) holding the calibration's neutral pulses.
    """

    def __init__(self, settings: DriverSettings, protocol: Protocol, calibration: Calibration,
                 calibration_path: str = '',
                 serial_factory: typing.Callable[..., typing.Any] | None = None,
                 clock: typing.Callable[[], float] | None = None) -> None:
        """Build the link and its chain; inactive, nothing commanded yet."""
        self.settings = settings
        self.protocol = protocol
        self.cal = calibration
        self.calibration_path = calibration_path
        self.names = joint_names(settings.n_segments)
        self._index = calibration.index()
        self._angles = [0.0] * len(self.names)
        self.watchdog = CommandWatchdog(settings.command_timeout_s)
        self.rate = RateMeter()
        self._rate_warned = False
        self._clamp_warned: set[str] = set()
        self._stamp_warned = False
        self._following = False
        self._logged: dict[str, float] = {}
        self.active = False
        self.mode = 'waiting'
        self._inactive_since = 0.0
        # The link and the stamped commands it follows (on its clock): one chain for the
        # robot and the simulation (snake_driver.actuation.servo_chain).
        servo = None if settings.servo_class == 'none' else servo_profile(settings.servo_class)
        self.link: ServoLink
        self.chain: ActuationChain
        self.link, self.chain = servo_chain(
            protocol, calibration, link_config(settings), settings.command_extrapolation_s,
            serial_factory=serial_factory, clock=clock, servo=servo)

    # Configuration ------------------------------------------------------------------------
    def setup_log(self) -> tuple[LogLine, ...]:
        """Return configure's lines: what the line carries and, if less, that it is less."""
        s, settings = self.link, self.settings
        config = s.config
        log = [LogLine(
            'info',
            f'{settings.protocol} on {config.port} at {config.baud} baud, calibration '
            f'{self.calibration_path}: {s.bytes_per_frame} bytes a frame for '
            f'{len(self.names)} servos, the line carries at most '
            f'{s.frame_rate_limit_hz:.1f} frames/s; sending at {1.0 / s.frame_period_s:.1f} '
            f'Hz with a {s.move_time_ms} ms move time')]
        if s.frame_period_s > 1.0 / settings.frame_rate_hz * 1.0001:
            log.append(LogLine(
                'warning', f'frame_rate_hz = {settings.frame_rate_hz:g} is more than the line '
                f'carries at {config.baud} baud: sending at {1.0 / s.frame_period_s:.1f} Hz'))
        return tuple(log)

    def start(self, now_s: float) -> None:
        """Start the link's thread at now_s (configured: the servos hold neutral, inactive)."""
        self.link.start()
        self.mode = 'inactive'
        self._inactive_since = now_s

    def set_settings(self, settings: DriverSettings) -> None:
        """Take new (validated) settings: the watchdog's timeout and the chain's reach live."""
        self.settings = settings
        self.watchdog.timeout_s = settings.command_timeout_s
        # Live, as documented: past the frames' lead (servo_chain's rule), at once.
        self.chain.extrapolation_s = settings.command_extrapolation_s + max(self.link.lead_s)

    # The lifecycle ------------------------------------------------------------------------
    def activate(self) -> tuple[LogLine, ...]:
        """Forward joint_commands from now on (a fresh watchdog, waiting for the first)."""
        self.active = True
        self.mode = 'waiting'
        self.watchdog = CommandWatchdog(self.settings.command_timeout_s)
        return (LogLine('info', 'active: forwarding joint_commands'),)

    def deactivate(self, now_s: float) -> tuple[LogLine, ...]:
        """Ignore joint_commands from now_s on and ease the servos to neutral."""
        self.active = False
        self.mode = 'inactive'
        self._inactive_since = now_s
        self._ease_to_neutral()
        self._angles = [0.0] * len(self._angles)
        return (LogLine('info', 'inactive: easing to neutral, joint_commands ignored'),)

    def shutdown(self) -> tuple[LogLine, ...]:
        """Ease to neutral (then stop the pulses if on_shutdown is release), stop the link."""
        self.active = False
        link, settings = self.link, self.settings
        log: list[LogLine] = []
        release = settings.on_shutdown == 'release'
        timeout_s = settings.shutdown_timeout_s
        link.submit(self.cal.neutral_pulses(), self._ease_speeds())
        if not link.shutdown(release=release, timeout_s=timeout_s):
            log.append(LogLine('warning', 'shutdown: the servos did not reach neutral in '
                               f'{timeout_s:g} s'))
        if release and not self.protocol.has_release:
            log.append(LogLine('warning', f'on_shutdown = release: {self.protocol.name} '
                               'cannot stop the pulses; left at neutral'))
        log.extend(self.link_events())
        return tuple(log)

    # Inputs -------------------------------------------------------------------------------
    def command(self, names: typing.Sequence[typing.Any],
                positions: typing.Sequence[typing.Any],
                velocities: typing.Sequence[typing.Any], stamp_sec: int, stamp_nanosec: int,
                now_s: float, mono_s: float) -> tuple[LogLine, ...]:
        """
        Take a joint_commands message arrived at now_s (node clock), mono_s (link clock).

        Inactive, it is ignored (a warning, throttled, from a second after the node went
        inactive). A rejected one is ignored and the targets held (a throttled warning).
        Otherwise it feeds the watchdog and the rate meter, its targets go to the chain at
        its stamp on the link's clock, and the link follows the chain.
        """
        log: list[LogLine] = []
        if not self.active:
            # Not in the moment between configure and activate of a launch file.
            if now_s - self._inactive_since > INACTIVE_GRACE_S:
                self._log(log, 'inactive (lifecycle): joint_commands ignored; activate to '
                          'drive the servos', 'inactive', INACTIVE_WARN_PERIOD_S, mono_s)
            return tuple(log)
        try:
            cmd = parse_joint_targets(names, positions, velocities, self._index)
        except JointCommandRejected as e:
            self._log(log, f'joint_commands ignored, targets held: {e}', 'rejected',
                      REJECTED_WARN_PERIOD_S, mono_s)
            return tuple(log)
        self.watchdog.feed(now_s)
        self.rate.tick(now_s)
        for i, a in zip(cmd.keys, cmd.positions):
            self._angles[i] = a
        for j, a in zip(self.cal.joints, self._angles):
            lo, hi = j.angle_limits_rad()
            if not lo - 1e-9 <= a <= hi + 1e-9 and j.name not in self._clamp_warned:
                self._clamp_warned.add(j.name)
                log.append(LogLine(
                    'warning', f'{j.name} = {a:.3f} rad is outside its pulse limits '
                    f'[{j.min_us:g}, {j.max_us:g}] us ({lo:.3f} .. {hi:.3f} rad): clamped'))
        t = self.link_time_of(stamp_sec, stamp_nanosec, now_s, mono_s, log)
        self.chain.command(t, cmd.positions, cmd.velocities, index=cmd.keys)
        if not self._following:
            self.link.follow(self.chain.pulses_at)
            self._following = True
        self.mode = 'active'
        self._check_rate(log)
        return tuple(log)

    def link_time_of(self, stamp_sec: int, stamp_nanosec: int, now_s: float, mono_s: float,
                     log: list[LogLine]) -> float:
        """
        Return a command's stamp on the link's clock: mono_s plus its age on the node clock.

        Unstamped, or more than a second from now_s (the clocks differ), the command counts
        as of its arrival, mono_s; the latter is said once (into log).
        """
        stamp_s = stamp_sec + stamp_nanosec * 1e-9
        if stamp_s == 0.0 or abs(stamp_s - now_s) > 1.0:
            if stamp_s != 0.0 and not self._stamp_warned:
                self._stamp_warned = True
                log.append(LogLine(
                    'warning',
                    f"joint_commands stamped {stamp_s - now_s:+.3f} s from this node's clock "
                    '(use_sim_time set on one node but not the other?): taking each command '
                    'as of its arrival (said once)'))
            return mono_s
        return stamp_s - now_s + mono_s

    def _check_rate(self, log: list[LogLine]) -> None:
        s = self.link
        link_hz = 1.0 / s.frame_period_s
        if not self._rate_warned and self.rate.count >= 20 and \
                self.rate.rate_hz > 1.05 * link_hz:
            self._rate_warned = True
            log.append(LogLine(
                'warning', f'joint_commands arrive at {self.rate.rate_hz:.0f} Hz but the '
                f'driver sends {link_hz:.1f} frames/s (frame_rate_hz = '
                f'{self.settings.frame_rate_hz:g}; the line carries at most '
                f'{s.frame_rate_limit_hz:.1f} frames/s of {s.bytes_per_frame} bytes at '
                f'{s.config.baud} baud): sending the newest command each frame (said once)'))

    # The tick -----------------------------------------------------------------------------
    def tick(self, now_s: float) -> DriverTick:
        """
        Tick at now_s: the link's events, the command watchdog, the joint_states positions.

        Active, a silence longer than command_timeout_s applies on_timeout once: neutral
        eases to neutral, hold keeps the last targets (a warning either way).
        """
        log = list(self.link_events())
        if self.active and self.watchdog.expired(now_s):
            if self.settings.on_timeout == 'neutral':
                self.mode = 'timeout_neutral'
                self._ease_to_neutral()
                self._angles = [0.0] * len(self._angles)
                action = 'easing to neutral'
            else:
                self.mode = 'timeout_hold'
                action = 'holding the last targets'
            log.append(LogLine('warning', f'no joint_commands for {self.watchdog.timeout_s:g} '
                               f's: {action}'))
        return DriverTick(tuple(log), self.positions())

    def positions(self) -> tuple[float, ...] | None:
        """Return the joint_states positions now (None while the link is down)."""
        link = self.link
        s = link.status()
        if not s.link_up:
            return None  # nothing is acknowledged while the link is down
        use_readback = link.config.readback and self.protocol.has_readback and \
            s.readback_age_s < max(0.5, 3.0 / max(link.config.query_rate_hz, 1e-3))
        pos = []
        for i, j in enumerate(self.cal.joints):
            p = s.readback_pulses[i] if use_readback and s.readback_pulses[i] else \
                s.sent_pulses[i]
            pos.append(j.angle_rad(p) if p else float('nan'))
        return tuple(pos)

    def link_events(self) -> tuple[LogLine, ...]:
        """Return (and forget) the link's events as log lines ('warn' is 'warning')."""
        levels = {'info': 'info', 'warn': 'warning'}
        return tuple(LogLine(levels.get(level, 'error'), text)
                     for level, text in self.link.drain_events())

    def diagnostics(self, now_s: float) -> tuple[str, str, list[tuple[str, typing.Any]]]:
        """Return /diagnostics' level, message and key/values at now_s."""
        link = self.link
        s = link.status()
        if not s.link_up:
            level = 'error'
            message = f'link down: {s.last_error}' if s.last_error else 'link down'
        elif s.last_error or self.mode.startswith('timeout'):
            level = 'warn'
            message = 'link up; ' + (s.last_error or self.mode.replace('_', ' '))
        elif not self.active:
            level, message = 'ok', 'link up; inactive (lifecycle): holding neutral'
        else:
            level, message = 'ok', 'link up'
        age = self.watchdog.age_s(now_s)
        values: list[tuple[str, typing.Any]] = [
            ('link', 'up' if s.link_up else 'down'),
            ('state', s.state),
            ('protocol', self.protocol.name),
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
            ('lifecycle', 'active' if self.active else 'inactive'),
            ('command_state', self.mode),
            ('command_age_s', 'none' if age is None else f'{age:.2f}'),
            ('command_rate_hz', f'{self.rate.rate_hz:.1f}'),
            ('readback', 'on' if link.config.readback and self.protocol.has_readback
             else 'off'),
            ('readback_age_s', f'{s.readback_age_s:.2f}'),
        ]
        if s.firmware:
            values.append(('firmware', s.firmware))
        if s.controller_errors is not None:
            values.append(('controller_errors', maestro_error_text(s.controller_errors)))
        if s.battery_mv is not None:
            values.append(('battery_mv', s.battery_mv))
        return level, message, values

    # Internals ----------------------------------------------------------------------------
    def _ease_to_neutral(self) -> None:
        """Leave the commands: ease every servo to neutral at ease_speed_rad_s."""
        self._following = False
        self.link.submit(self.cal.neutral_pulses(), self._ease_speeds())
        # The chain starts from neutral too: a later command that names some joints moves
        # those, and the rest stay where the ease takes them, not back to their old targets.
        self.chain.hold([0.0] * len(self.names))

    def _ease_speeds(self) -> list[float]:
        v = self.settings.ease_speed_rad_s
        return [v * j.us_per_rad for j in self.cal.joints]

    def _log(self, log: list[LogLine], text: str, key: str, period_s: float,
             mono_s: float) -> None:
        # One warning per key and period on the link's (wall) clock, as rclpy's
        # throttle_duration_sec did per call site: the first, then none for period_s.
        last = self._logged.get(key)
        if last is not None and 0.0 <= mono_s - last < period_s:
            return
        self._logged[key] = mono_s
        log.append(LogLine('warning', text))
