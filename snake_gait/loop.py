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
gait_node's loop without ROS: its inputs, its watchdog, its IMU queue and its tick.

GaitLoop is configured only by GaitParams and GaitNodeSettings and driven with plain values
and times on the node clock: gait_command / cmd_vel / imu as messages arrive, tick at every
timer tick. Each call returns the log lines the node writes (LogLine: level and text, already
throttled on the node clock). gait_node unpacks messages into these calls and packs what
tick returns; the in-process pipeline (snake_sim.evaluation.episode), the replay
(snake_sim.replay.runner) and the benchmarks drive the same object, so their figures are
figures of the node's own rules.
"""

import math
import typing

from snake_common import quaternion
from snake_gait import generator as gen_mod
from snake_gait.commands import CommandWatchdog, default_cmd_vel_gains, ParsedCommand
from snake_gait.commands import parse_gait_command, twist_to_command
from snake_gait.corrections import HeadSensors
from snake_gait.generator import GaitGenerator, GaitOutput
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.params import GaitParams

IMU_QUEUE_MAX = 256         # head/imu samples kept between two ticks (the oldest are dropped)
# A command's delivery from gait_node to driver_node (DDS on one machine: a few ms), allowed
# on top of the path's lead and a tick in how far ahead the commands are sent.
COMMAND_DELIVERY_S = 0.005
# The longest lead (and frame period) a command path may report, s.
MAX_LEAD_S = 0.5
IMU_WARN_PERIOD_S = 2.0     # one head/imu warning per kind of problem in this long
COMMAND_WARN_PERIOD_S = 2.0  # one gait/command or cmd_vel warning per topic and kind
EVENT_WARN_PERIOD_S = 5.0   # a repeated gait warning or flag at most once in this long
_FLAG_TEXT = {
    gen_mod.CORRECTION_SCALED: 'head correction scaled down (g = {g:.3f}) to keep joint 1 '
                               'within +-{lim:.3f} rad',
    gen_mod.GAMMA_CLAMPED: 'gamma target {gt:.3f} rad reduced so that alpha + |gamma| stays '
                           'within +-{lim:.3f} rad',
    gen_mod.SLEW_LIMITED: 'a joint target was held to servo_max_speed_rad_s = {v:.2f} rad/s',
    gen_mod.JOINT_CLAMPED: 'a joint target was clamped to +-{lim:.3f} rad',
}
# (sample time on the node clock s, yaw rad or None, yaw rate rad/s)
ImuQueued = tuple[float, float | None, float]


class LogLine(typing.NamedTuple):
    """One line for the node's logger: level 'info', 'warning' or 'error', and the text."""

    level: str
    text: str


class Tick(typing.NamedTuple):
    """What one tick gives: the gait's output, the lines to log, whether the watchdog fired."""

    output: GaitOutput
    log: tuple[LogLine, ...]
    watchdog_stopped: bool


def imu_sample(stamp_sec: int, stamp_nanosec: int,
               orientation: typing.Sequence[float] | None, yaw_rate_rad_s: float,
               now_s: float, timeout_s: float, latency_s: float) -> ImuQueued | str:
    """
    Return (sample time s, yaw rad or None, yaw rate rad/s) of a head IMU reading, or the problem.

    A sensor_msgs/Imu unpacked: its header stamp, its orientation quaternion (x, y, z, w; None
    when orientation_covariance[0] == -1, no orientation by the message's convention) and
    angular_velocity.z. The quaternion is normalised (scaled first, so finite huge components
    do not overflow); a near-zero or non-finite norm is refused. The sample time is the header
    stamp when it is plausible (0 <= age < timeout_s on the node clock, now_s), else the
    arrival time less latency_s.
    """
    w = yaw_rate_rad_s
    if not math.isfinite(w):
        return f'angular_velocity.z = {w!r} is not finite'
    yaw = None
    if orientation is not None:
        try:
            yaw = quaternion.yaw(*quaternion.unit(*orientation))
        except ValueError as e:
            return str(e)
    stamp_s = stamp_sec + stamp_nanosec * 1e-9
    age = now_s - stamp_s
    t = stamp_s if 0.0 <= age < timeout_s else now_s - latency_s
    return t, yaw, w


class GaitLoop:
    """
    gait_node's rules on plain values: commands in, the watchdog, IMU samples, the tick.

    params: the GaitParams; settings: gait_node's GaitNodeSettings (rate_hz, the watchdog's
    command_timeout_s, the cmd_vel gains, the IMU's timeout and latency). generator: what
    the tick advances (anything with GaitGenerator's command, step, params and names;
    default GaitGenerator(params)). Times are the node clock's: seconds for the inputs,
    integer nanoseconds for the tick (its dt rule).
    """

    def __init__(self, params: GaitParams, settings: GaitNodeSettings,
                 generator: typing.Any = None) -> None:
        """Build the generator (default) and the watchdog; nothing has arrived yet."""
        self.gen = GaitGenerator(params) if generator is None else generator
        self.settings = settings
        self.watchdog = CommandWatchdog(settings.command_timeout_s)
        self._imu_queue: list[ImuQueued] = []
        self._logged: dict[str, float] = {}
        self._last_tick_ns: int | None = None
        self._gains = self._cmd_vel_gains(params, settings)
        self._lead_s = 0.0
        self._timing: tuple[float, float] | None = None
        self.command_lead_s = 0.0

    @property
    def params(self) -> GaitParams:
        """Return the GaitParams in force."""
        return typing.cast(GaitParams, self.gen.params)

    @property
    def names(self) -> tuple[str, ...]:
        """Return the joint names, in gait order."""
        return tuple(self.gen.names)

    # Configuration ------------------------------------------------------------------------
    def set_params(self, params: GaitParams) -> None:
        """Take new (validated) gait parameters from the next tick on."""
        self.gen.set_params(params)
        self._gains = self._cmd_vel_gains(params, self.settings)

    def set_settings(self, settings: GaitNodeSettings) -> None:
        """Take new (validated) node settings: the watchdog's timeout, gains, IMU rules."""
        if settings.command_timeout_s != self.settings.command_timeout_s:
            self.watchdog.timeout_s = settings.command_timeout_s
        self.settings = settings
        self._gains = self._cmd_vel_gains(self.params, settings)
        self._set_lead()

    def set_actuation_timing(self, lead_s: float, frame_period_s: float) -> None:
        """
        Take what the command path reports (snake_driver.actuation.ActuationTiming).

        A frame acts lead_s after the driver sends it: from now on every tick's output is
        the gait's state command_lead_s ahead (lead_s, a tick, COMMAND_DELIVERY_S), for the
        stamp tick time + command_lead_s, so that the chain finds a command on either side
        of each frame's time of effect and interpolates instead of extrapolating. The IMU
        samples are aged from that stamp, so the learning still demodulates each one at the
        gait's phase when it was taken. frame_period_s goes to the feedback correction
        (GaitGenerator.set_actuation).
        """
        self._lead_s = max(0.0, float(lead_s))
        self._set_lead()
        if hasattr(self.gen, 'set_actuation'):
            self.gen.set_actuation(frame_period_s)

    def actuation_timing(self, values: typing.Sequence[float]) -> list[LogLine]:
        """
        actuation/timing arrived: [lead_s, frame_period_s] (the command path's report).

        Applied (set_actuation_timing) and said in one line when it changes; a report that
        is not two numbers, a lead outside 0 .. MAX_LEAD_S or a period outside (0,
        MAX_LEAD_S] is refused with a warning.
        """
        try:
            lead, period = (float(v) for v in values)
        except (TypeError, ValueError):
            return [LogLine('warning', 'actuation/timing ignored: expected [lead_s, '
                            f'frame_period_s], got {list(values)!r}')]
        if not (0.0 <= lead <= MAX_LEAD_S and 0.0 < period <= MAX_LEAD_S):
            return [LogLine('warning', f'actuation/timing ignored: lead {lead!r} s, frame '
                            f'period {period!r} s (0 .. {MAX_LEAD_S:g} s)')]
        if (lead, period) == self._timing:
            return []
        self._timing = (lead, period)
        self.set_actuation_timing(lead, period)
        return [LogLine('info', f'command path: frames act {lead * 1000.0:.1f} ms after they '
                        f'are sent, {1.0 / period:.1f} frames/s: joint_commands are sent '
                        f'{self.command_lead_s * 1000.0:.1f} ms ahead')]

    def _set_lead(self) -> None:
        self.command_lead_s = (self._lead_s + 1.0 / self.settings.rate_hz + COMMAND_DELIVERY_S
                               if self._lead_s > 0.0 else 0.0)

    @staticmethod
    def _cmd_vel_gains(params: GaitParams,
                       settings: GaitNodeSettings) -> tuple[float, float]:
        derived = default_cmd_vel_gains(params.n_segments, settings.spacing_m)
        return (settings.cmd_vel_omega_gain or derived[0],
                settings.cmd_vel_gamma_gain or derived[1])

    # Inputs -------------------------------------------------------------------------------
    def apply(self, parsed: ParsedCommand, topic: str, now_s: float) -> list[LogLine]:
        """Apply a parsed command (its values; the watchdog is fed) or say what is wrong."""
        log: list[LogLine] = []
        if parsed.error:
            self._log(log, parsed.error, f'{topic} error', COMMAND_WARN_PERIOD_S, now_s)
            return log
        if parsed.unknown:
            self._log(log, f'{topic}: unknown names {list(parsed.unknown)} ignored (known: '
                      'omega, alpha, gamma)', f'{topic} unknown', COMMAND_WARN_PERIOD_S, now_s)
        if parsed.values:
            self.gen.command(**parsed.values)
            self.watchdog.feed(now_s)
        return log

    def gait_command(self, names: typing.Sequence[typing.Any],
                     positions: typing.Sequence[typing.Any], now_s: float) -> list[LogLine]:
        """gait/command arrived at now_s (its name and position arrays)."""
        return self.apply(parse_gait_command(names, positions), 'gait/command', now_s)

    def cmd_vel(self, linear_x: float, angular_z: float, now_s: float) -> list[LogLine]:
        """cmd_vel arrived at now_s (its linear.x m/s and angular.z rad/s)."""
        return self.apply(twist_to_command(linear_x, angular_z, *self._gains), 'cmd_vel',
                          now_s)

    def imu(self, stamp_sec: int, stamp_nanosec: int,
            orientation: typing.Sequence[float] | None, yaw_rate_rad_s: float,
            now_s: float) -> list[LogLine]:
        """head/imu arrived at now_s: queue the sample for the next tick (see imu_sample)."""
        s = self.settings
        sample = imu_sample(stamp_sec, stamp_nanosec, orientation, yaw_rate_rad_s, now_s,
                            s.imu_timeout_s or 1.0, s.imu_latency_s)
        log: list[LogLine] = []
        if isinstance(sample, str):
            # One throttle per kind of problem (field and reason), not per value.
            kind = 'imu ' + sample.split(' ', 1)[0] + sample.rsplit(' ', 2)[-1]
            self._log(log, f'head/imu ignored: {sample}', kind, IMU_WARN_PERIOD_S, now_s)
            return log
        if len(self._imu_queue) >= IMU_QUEUE_MAX:
            del self._imu_queue[0]
        self._imu_queue.append(sample)
        return log

    # The tick -----------------------------------------------------------------------------
    def tick(self, now_ns: int) -> Tick:
        """
        Advance the gait: the timer fired at now_ns (integer ns on the node clock).

        dt from integer nanoseconds: seconds since 1970 as a float lose 0.2 us, enough for a
        slew-limited step to exceed servo_max_speed_rad_s * (stamp difference). The first
        tick advances one period, a clock that went back none.
        """
        last = self._last_tick_ns
        if last is None or now_ns < last:
            dt = 1.0 / self.settings.rate_hz if last is None else 0.0
        else:
            dt = (now_ns - last) * 1e-9
        self._last_tick_ns = now_ns
        return self.step(dt, now_ns * 1e-9)

    def step(self, dt: float, now_s: float,
             sensors: HeadSensors | typing.Sequence[HeadSensors] | None = None) -> Tick:
        """
        Advance the gait by dt s at now_s: the watchdog, then the queued IMU samples.

        sensors: given instead of the queue (an exact head yaw, no IMU), or None: every
        sample queued since the last tick, oldest first, aged to the time the output is for
        (now_s + command_lead_s).
        """
        log: list[LogLine] = []
        stopped = self.watchdog.expired(now_s)
        if stopped:
            log.append(LogLine('warning', f'no gait/command or cmd_vel for '
                               f'{self.watchdog.timeout_s:g} s: stopping (omega -> 0)'))
            self.gen.command(omega=0.0)
        if sensors is None:
            queue, self._imu_queue = self._imu_queue, []
            # Aged from the time the output is for: the stamp, command_lead_s ahead.
            t_for = now_s + self.command_lead_s
            sensors = tuple(HeadSensors(yaw, rate, max(0.0, t_for - t))
                            for t, yaw, rate in queue) or None
        out = self.gen.step(dt, sensors)
        for level, text in out.events:
            # Estimates, fallbacks and state changes are rare: all logged; repeated problems
            # (a bad sample) at most every 5 s per kind.
            self._log(log, text, text[:32] if level == 'warning' else text,
                      EVENT_WARN_PERIOD_S, now_s, level)
        if out.flags:
            p = self.params
            for flag in sorted(out.flags):
                if self._throttled(flag, EVENT_WARN_PERIOD_S, now_s):
                    continue        # not formatted: a flag can be up at every tick
                text = _FLAG_TEXT[flag].format(g=out.correction_g, lim=p.joint_limit_rad,
                                               gt=self.gen.targets['gamma'],
                                               v=p.servo_max_speed_rad_s)
                self._log(log, text, flag, EVENT_WARN_PERIOD_S, now_s)
        return Tick(out, tuple(log), stopped)

    def _log(self, log: list[LogLine], text: str, key: str, period_s: float, now_s: float,
             level: str = 'warning') -> None:
        # One line per key and period on the node clock: the gait's events, the flags and
        # the IMU's problems come from one call site each, so a per-site throttle would hide
        # all but one kind.
        if self._throttled(key, period_s, now_s):
            return
        self._logged[key] = now_s
        log.append(LogLine(level, text))

    def _throttled(self, key: str, period_s: float, now_s: float) -> bool:
        last = self._logged.get(key)
        return last is not None and 0.0 <= now_s - last < period_s
