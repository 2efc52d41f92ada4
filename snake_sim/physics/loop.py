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
sim_node's loop without ROS: pacing, the time mapping, command following, the publish schedule.

SimLoop is configured only by SimParams and SimNodeSettings and owns the simulation (a
SnakeSim), its command path and its IMU model. It is driven with plain values: a command
as joint_commands arrives (names, positions, velocities, stamp), tick at every wall-clock
timer tick, and reads its two clocks through Clocks (the steady wall clock and the node
clock, integer nanoseconds: a test or a replay hands it fixed ones). Each call returns
Outputs: what is due for publication at each physics step, in order and with its stamp
(Publication: /clock, head/imu, the state messages, the camera), the lines to log (LogLine,
throttled here on the node clock) and whether a lockstep /clock waits for its gap (with
on_step set, each physics step's share goes there as the step is made). sim_node unpacks
messages into these calls and packs what they return (snake_sim.messages); the physics
stays in snake_sim.physics.sim.

Pacing: real_time follows the wall clock from an anchor (a backlog beyond MAX_BACKLOG_S is
dropped and counted); as fast as possible steps FAST_BATCH_S of sim time per tick; lockstep
advances one lockstep_period_s per joint_commands stamped in the current period.
"""

import dataclasses
import math
import typing

import numpy as np

from snake_gait.commands import JointCommandRejected, parse_joint_targets
from snake_gait.loop import LogLine
from snake_sim.messages import StateSample
from snake_sim.physics.actuation import make_actuation
from snake_sim.physics.params import SimNodeSettings, SimParams
from snake_sim.physics.recorder import SeriesRecorder
from snake_sim.physics.sensors import advance, ImuModel, ImuSample
from snake_sim.physics.sim import SnakeSim

if typing.TYPE_CHECKING:   # imported where it is used: only with a serial line
    from snake_sim.hil.serial_bridge import SerialBridge

TICK_S = 0.005             # wall period of the stepping timer, s
MAX_COMMAND_AGE_S = 0.25  # a command stamped further from now than this counts as new
MAX_BACKLOG_S = 0.25       # real time: a longer lag is dropped, not caught up
FAST_BATCH_S = 1.0 / 30.0  # as fast as possible: sim time stepped per timer tick, s
LOCKSTEP_REPUBLISH_S = 0.2  # lockstep: while waiting, /clock again this often (wall), s
LOCKSTEP_WARN_S = 5.0       # lockstep: warn once when no command came for this long, s
LOCKSTEP_SETTLE_S = 0.5     # lockstep: the gait's topics matched this long before starting
REJECTED_WARN_PERIOD_S = 2.0  # one 'joint_commands rejected' warning in this long
BACKLOG_WARN_PERIOD_S = 5.0   # one 'cannot keep up with real time' warning in this long
GAIT_STATE_WARN_PERIOD_S = 5.0  # one 'gait/state ignored' warning in this long

# What a Publication is: the kinds sim_node publishes.
CLOCK = 'clock'      # /clock at stamp_ns
IMU = 'imu'          # head/imu of data (an ImuSample)
STATE = 'state'      # joint_states, odom, body/odom and TF of data (a StateSample)
CAMERA = 'camera'    # head_camera/image_raw and camera_info of data (an (H, W, 3) RGB frame)


class Clocks(typing.NamedTuple):
    """The loop's two clocks, each read as integer nanoseconds."""

    wall_ns: typing.Callable[[], int]   # steady (never jumps): pacing, lockstep, reports
    node_ns: typing.Callable[[], int]   # the node clock: command age, stamps without /clock


class GaitPresence(typing.NamedTuple):
    """Lockstep, before the first period: who is on the gait's topics (graph counts)."""

    command_publishers: int   # publishers of joint_commands
    clock_subscribers: int    # subscribers of /clock
    imu_subscribers: int      # subscribers of head/imu


class Publication(typing.NamedTuple):
    """One message (set) due: its kind (CLOCK, IMU, STATE, CAMERA), stamp (ns) and data."""

    kind: str
    stamp_ns: int
    data: typing.Any = None


@dataclasses.dataclass
class Outputs:
    """What one call gives the node: publications in order, log lines, a /clock to time."""

    publications: list[Publication] = dataclasses.field(default_factory=list)
    log: list[LogLine] = dataclasses.field(default_factory=list)
    # Lockstep: a period was advanced; its /clock goes out lockstep_clock_gap_s (wall)
    # later (clock_timer, then), not now.
    clock_after_gap: bool = False


class Lockstep:
    """The bookkeeping of sim-owned time in lockstep (pure): periods, commands, stalls."""

    def __init__(self, period_s: float, wall_s: float) -> None:
        """Start at period 0 (clock 0), at wall time wall_s (s)."""
        self.period_ns = int(round(period_s * 1e9))
        self.clock_ns = 0          # the time published last: periods x period
        self.periods = 0
        self.late = 0              # commands stamped before the current period
        self.first_command = False
        self.last_clock_wall_s = wall_s
        self.since_wall_s = wall_s
        self.matched_wall_s: float | None = None
        self.clock_pending = False
        self._warned = False

    def command(self, stamp_ns: int) -> bool:
        """Return True if a command stamped stamp_ns (ns) opens the next period."""
        if self.periods == 0 or stamp_ns < self.clock_ns:
            self.late += self.periods > 0
            return False
        self.first_command = True
        return True

    def advanced(self, wall_s: float) -> None:
        """Count one period done at wall time wall_s (s)."""
        self.periods += 1
        self.clock_ns = self.periods * self.period_ns
        self.since_wall_s = wall_s
        self._warned = False

    def stalled(self, wall_s: float) -> str | None:
        """Return a warning (once per stall) when no command came for LOCKSTEP_WARN_S."""
        if self._warned or wall_s - self.since_wall_s < LOCKSTEP_WARN_S:
            return None
        self._warned = True
        what = ('no gait (joint_commands publisher, /clock subscriber) yet'
                if self.periods == 0 else 'no joint_commands yet' if not self.first_command
                else 'no joint_commands for this period')
        return (f'lockstep: {what} after {LOCKSTEP_WARN_S:g} s (wall): the simulation waits '
                f'at {self.clock_ns * 1e-9:.3f} s; is gait_node running with use_sim_time?')


class SimLoop:
    """
    sim_node's rules on plain values: commands in, pacing, time, what is due, the report.

    params: the SimParams (objects: the scene); settings: sim_node's SimNodeSettings;
    clocks: where the wall and node times come from. ValueError names a combination the
    settings cannot run (lockstep without publish_clock). Builds the SnakeSim (settings.gui),
    the command path (settings.actuation) and the IMU model, then reads both clocks: the
    real-time anchor.
    """

    # Set by open_serial_line (serial_port): the board's joints in the simulation's order.
    _serial_index: list[int]

    def __init__(self, params: SimParams, settings: SimNodeSettings, clocks: Clocks, *,
                 client: typing.Any = None, actuation_pulse_phase_s: float = 0.0) -> None:
        """
        Check the settings, build the simulation, anchor the clocks.

        What only the in-process pipeline sets (snake_sim.evaluation.episode): client, the
        BulletClient to build the world in (None: SnakeSim's own); actuation_pulse_phase_s,
        when a PWM board's output pulses start (s, sim time; the node's board starts them at 0).
        """
        if settings.lockstep and not settings.publish_clock:
            raise ValueError('lockstep = true needs publish_clock = true (the simulation '
                             'owns time)')
        self.params = params
        self.settings = settings
        self.clocks = clocks
        self.serial: SerialBridge | None = None   # the serial line behind which it stands
        self.sim = SnakeSim(params, client=client, gui=settings.gui)
        self.names = list(self.sim.joint_names)
        self.follower = make_actuation(settings.actuation, self.names,
                                       settings.command_extrapolation_s,
                                       phase_s=settings.actuation_phase_s,
                                       baud=settings.actuation_baud, step_s=params.dt_s,
                                       servo_class=settings.actuation_servo_class,
                                       pulse_phase_s=actuation_pulse_phase_s)
        self.imu = ImuModel(params)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.cmd_arrival_s: float | None = None   # node-clock seconds of the last good one
        # (keys, positions, sim time) of the last command
        self._last_cmd: tuple[typing.Any, np.ndarray, float] | None = None
        self.holding = False
        self.received = 0
        self.rejected = 0
        self.behind_s = 0.0
        self._next = {'state': 0.0, 'camera': 0.0}
        self.wall0_ns = clocks.wall_ns()
        self.sim_at_wall0_s = 0.0
        self.node_at_wall0_s = self._node_s()
        self._last_diag = (self.wall0_ns, 0.0)
        self.lock = Lockstep(settings.lockstep_period_s, self.wall0_ns * 1e-9)
        self.recorder: SeriesRecorder | None = None
        self.finished = False
        self.report: dict[str, typing.Any] | None = None
        # (sim time it took effect, phase, omega, alpha, gamma, correction)
        self.gait_reports: list[tuple[float, ...]] = []
        self._logged: dict[str, float] = {}
        # Called after every physics step with what it made due, which is then emptied (a
        # node publishes each step's messages as they come, as between the steps of a
        # tick); None: all of it comes back from the call.
        self.on_step: typing.Callable[[Outputs], None] | None = None
        if settings.report_path:
            self.recorder = SeriesRecorder(len(self.names), params.n_segments)

    # Configuration ------------------------------------------------------------------------
    def check_settings(self, settings: SimNodeSettings) -> None:
        """Raise ValueError if the running loop cannot switch to settings."""
        if self.settings.lockstep and not settings.publish_clock:
            raise ValueError('publish_clock must stay true in lockstep')
        if self.serial is not None and not settings.real_time:
            raise ValueError('real_time must stay true behind a serial line (serial_port)')

    def set_settings(self, settings: SimNodeSettings) -> None:
        """Take new (checked) settings from the next tick on; real time re-anchors."""
        old, self.settings = self.settings, settings
        if settings.real_time != old.real_time:
            # Real time follows the wall clock from here.
            self.wall0_ns = self.clocks.wall_ns()
            self.sim_at_wall0_s = self.sim.time_s
            self.node_at_wall0_s = self._node_s()
        self.follower.extrapolation_s = settings.command_extrapolation_s

    @property
    def actuation_timing(self) -> typing.Sequence[float] | None:
        """Return a simulated board's [lead_s, frame_period_s], or None (ideal path)."""
        return getattr(self.follower, 'timing', None)

    @property
    def awaiting_gait(self) -> bool:
        """Return True while a tick needs GaitPresence (lockstep, before the first period)."""
        return self.settings.lockstep and self.lock.periods == 0 and not self.finished

    def start_text(self) -> str:
        """Return the node's start-up line."""
        sp, settings = self.params, self.settings
        return (f'sim_node: {sp.n_segments} segments, {sp.ground} '
                f'ground, scene {",".join(sp.objects) or "flat"}, '
                f'{sp.physics_rate_hz:g} Hz physics, '
                f'{"real time" if settings.real_time else "as fast as possible"}'
                f'{", publishing /clock" if settings.publish_clock else ""}'
                f'{", in lockstep with joint_commands" if settings.lockstep else ""}'
                f'{self._serial_text()}')

    # The serial line ----------------------------------------------------------------------
    def open_serial_line(self) -> 'SerialBridge':
        """
        Stand behind settings.serial_port: a pty for the real driver_node, a board model.

        The real driver_node talks to the simulated board through a pty
        (snake_sim.hil.serial_bridge); the board runs on board_time_s. ValueError unless
        real_time and no lockstep (the driver runs on the wall clock).
        """
        from snake_driver.boards import SimulatedBoard
        from snake_driver.calibration import default_calibration_path, load_calibration
        from snake_driver.node_settings import DEFAULT_CALIBRATIONS
        from snake_sim.hil.serial_bridge import SerialBridge
        settings = self.settings
        if settings.lockstep or not settings.real_time:
            raise ValueError('serial_port needs real_time = true and lockstep = false (the '
                             'driver runs on the wall clock)')
        protocol = settings.serial_protocol
        path = settings.serial_calibration_file or \
            default_calibration_path(DEFAULT_CALIBRATIONS[protocol])
        cal = load_calibration(path, self.names)
        board = SimulatedBoard(protocol, cal, baud=settings.serial_baud or None)
        self._serial_index = [self.index[n] for n in cal.names]
        self.serial = SerialBridge(board, settings.serial_port, self.board_time_s)
        return self.serial

    def board_time_s(self) -> float:
        """Return the simulated board's time: the steady wall clock since the anchor, s."""
        # As the driver's: it never jumps back. The physics reads it at the wall instant of
        # its own sim time, which runs ahead when the simulation drops a backlog it cannot
        # catch up with (the servos then catch up with the board, as after a stall).
        return (self.clocks.wall_ns() - self.wall0_ns) * 1e-9

    def _serial_text(self) -> str:
        if self.serial is None:
            return ''
        b = self.serial.board
        return (f', servos from a simulated {b.protocol} board at {b.board.baud} bit/s on '
                f'{self.serial.path}')

    def _apply_serial(self, bridge: 'SerialBridge') -> None:
        # The board's mean output over the physics step (its pulse edges fall between the
        # steps), as the in-process path's BoardActuation reads it.
        targets = bridge.step_targets(self.sim.time_s - self.sim_at_wall0_s, self.params.dt_s)
        pos = np.full(len(self.names), math.nan)
        pos[self._serial_index] = targets
        self.sim.set_servo_targets(pos)

    # Inputs -------------------------------------------------------------------------------
    def command(self, names: typing.Sequence[typing.Any],
                positions: typing.Sequence[typing.Any],
                velocities: typing.Sequence[typing.Any], stamp_sec: int,
                stamp_nanosec: int) -> Outputs:
        """
        joint_commands arrived (its name, position and velocity arrays, its header stamp).

        A rejected command is counted and said (throttled); a good one goes to the command
        path for the sim time its stamp maps to (command_time), arriving at present_s, and
        in lockstep one stamped in the current period advances the next (its physics steps
        are in the Outputs).
        """
        out = Outputs()
        try:
            # Linear checks; velocities clamped so that the extrapolation stays finite.
            cmd = parse_joint_targets(names, positions, velocities, self.index,
                                      self.params.joint_limit_rad)
        except JointCommandRejected as e:
            self.rejected += 1
            self._log(out.log, f'joint_commands rejected: {e}: ignored', 'rejected',
                      REJECTED_WARN_PERIOD_S)
            return out
        vel = None if cmd.velocities is None else np.asarray(cmd.velocities, dtype=float)
        pos = np.asarray(cmd.positions, dtype=float)
        t_cmd = self.command_time(stamp_sec, stamp_nanosec)
        last = self._last_cmd
        if (last is not None and last[0] == cmd.keys and np.array_equal(last[1], pos)
                and vel is not None and np.any(vel != 0.0)):
            # The same positions and a velocity again: the same command re-sent
            # (ros2_control's topic-based hardware sends its last command every
            # controller_manager update, each stamped anew), followed from its first time,
            # not restarted at every copy. A held position (no velocity: the gait at rest
            # sends one every tick) is the same target at any time, so each keeps its own
            # time, as the robot's driver gets it: a board's chain interpolates between its
            # commands, and from the first copy it would find none before the next move.
            t_cmd = last[2]
        self._last_cmd = (cmd.keys, pos, t_cmd)
        # It arrives now: ahead of its stamp when the gait sends by the board's lead.
        self.follower.command(t_cmd, pos, vel, cmd.keys, now_s=self.present_s())
        self.cmd_arrival_s = self._node_s()
        self.received += 1
        if self.holding:
            out.log.append(LogLine('info', 'joint_commands again: following them'))
        self.holding = False
        self._apply_command()
        if self.settings.lockstep:
            stamp_ns = stamp_sec * 1_000_000_000 + stamp_nanosec
            if self.lock.command(stamp_ns) and not self.finished:
                self._advance_period(out)
        return out

    def command_time(self, stamp_sec: int, stamp_nanosec: int) -> float:
        """
        Return the sim time (s) a command stamped so is for.

        With publish_clock the stamp is sim time (its integer nanoseconds, as stamped). In
        real time it is node-clock time, mapped onto sim time through the real-time anchor
        (the simulation follows the steady clock from it): not through "now", which runs
        ahead of the stepped simulation by up to a timer period and would put a jitter of
        that size into every command. Run as fast as possible, or with an implausible stamp
        (none, a bag replayed without --clock, a clock further than MAX_COMMAND_AGE_S off),
        the command counts as new: the simulation's present (its sim time).
        """
        now = self.sim.time_s
        stamp_ns = stamp_sec * 1_000_000_000 + stamp_nanosec
        if self.settings.publish_clock:
            t = stamp_ns * 1e-9
        elif self.settings.real_time:
            t = self.sim_time_of(stamp_sec + stamp_nanosec * 1e-9)
        else:
            return now
        if stamp_ns <= 0 or not abs(now - t) <= MAX_COMMAND_AGE_S:
            return now
        return t

    def command_age(self, stamp_sec: int, stamp_nanosec: int) -> float:
        """Return how long before the simulation's present a command stamped so was for, s."""
        return self.sim.time_s - self.command_time(stamp_sec, stamp_nanosec)

    def present_s(self) -> float:
        """
        Return when a message arriving now arrives, sim time (s).

        In lockstep the end of the period stepped last (its /clock, which the gait's tick
        and so its command answer), up to a physics step after the last step made: a
        command path with frames of its own (a board's link) runs up to it before it knows
        the command. Otherwise the last physics step's time.
        """
        if self.settings.lockstep:
            return self.lock.clock_ns * 1e-9
        return self.sim.time_s

    def sim_time_of(self, node_s: float) -> float:
        """Real time: return the sim time (s) of node-clock time node_s (s)."""
        return self.sim_at_wall0_s + (node_s - self.node_at_wall0_s)

    def node_time_of(self, sim_s: float) -> float:
        """Real time: return the node-clock time (s) of sim time sim_s (s)."""
        return self.node_at_wall0_s + (sim_s - self.sim_at_wall0_s)

    def _apply_command(self) -> None:
        pos, vel = self.follower.targets(self.sim.time_s)
        self.sim.set_joint_targets(pos, vel)

    def gait_state(self, names: typing.Sequence[str], positions: typing.Sequence[float],
                   stamp_sec: int, stamp_nanosec: int) -> list[LogLine]:
        """
        gait/state arrived (report_path set): keep the gait's phase, omega, alpha.

        Keyed by when they took effect: the stamp in sim-owned time (the gait's tick), else
        arrival; one out of order is dropped, a non-finite one said (throttled).
        """
        log: list[LogLine] = []
        values = dict(zip(names, positions))
        if not all(k in values for k in ('phase', 'omega', 'alpha')):
            return log
        bad = [k for k in ('phase', 'omega', 'alpha') if not math.isfinite(values[k])]
        if bad:   # one NaN phase made the whole report.json unwritable
            self._log(log, f'gait/state ignored for the report: {", ".join(bad)} not finite',
                      'gait_state', GAIT_STATE_WARN_PERIOD_S)
            return log
        t = (stamp_sec + stamp_nanosec * 1e-9 if self.settings.publish_clock
             else self.sim.time_s)
        if self.gait_reports and t < self.gait_reports[-1][0]:
            return log
        self.gait_reports.append((t, values['phase'], values['omega'], values['alpha'],
                                  values.get('gamma', math.nan),
                                  values.get('correction', math.nan)))
        return log

    def _check_timeout(self, log: list[LogLine]) -> None:
        timeout_s = self.settings.command_timeout_s
        if self.holding or not self.follower.active or timeout_s <= 0.0:
            return
        if self._node_s() - typing.cast(float, self.cmd_arrival_s) > timeout_s:
            self.holding = True
            self._last_cmd = None
            self.sim.hold_pose()
            self.follower.hold(self.sim.joint_positions)
            log.append(LogLine('warning', f'no joint_commands for {timeout_s:g} s: holding '
                               'the pose'))

    # Stepping -----------------------------------------------------------------------------
    def tick(self, gait: GaitPresence | None = None) -> Outputs:
        """
        Step as the pacing says: the stepping timer fired (every TICK_S of wall time).

        gait: who is on the gait's topics, asked for while awaiting_gait (lockstep waits
        for the gait before its first period; None: no graph to ask, in process, so the
        gait is there), else unused. First the command timeout (hold the pose); then real
        time steps up to the wall clock, as fast as possible FAST_BATCH_S, lockstep the
        first period once the gait is there (then republishes its clock while it waits).
        """
        out = Outputs()
        if self.finished:
            return out
        self._check_timeout(out.log)
        if self.settings.lockstep:
            self._tick_lockstep(out, gait)
            return out
        dt = self.params.dt_s
        if self.settings.real_time:
            wall = (self.clocks.wall_ns() - self.wall0_ns) * 1e-9
            target = self.sim_at_wall0_s + wall
            lag = target - self.sim.time_s
            if lag > MAX_BACKLOG_S:
                self.behind_s += lag - MAX_BACKLOG_S
                self._log(out.log, 'the simulation cannot keep up with real time (behind by '
                          f'{lag:.2f} s): dropping the backlog', 'backlog',
                          BACKLOG_WARN_PERIOD_S)
                self.sim_at_wall0_s -= lag - MAX_BACKLOG_S
                target = self.sim.time_s + MAX_BACKLOG_S
            steps = int((target - self.sim.time_s) / dt + 1e-9)
            if self.serial is not None and steps:
                # Every byte the driver wrote up to now is on the board before the physics
                # steps up to now (the bridge's thread may not have had the interpreter).
                self.serial.pump()
        else:
            steps = max(1, int(round(FAST_BATCH_S / dt)))
        for _ in range(steps):
            self._physics_step(out)
            if self.finished:
                break
        return out

    def _physics_step(self, out: Outputs) -> None:
        if self.serial is not None:
            self._apply_serial(self.serial)
        elif self.follower.active:
            self._apply_command()
        self.sim.step()
        recorder = self.recorder
        if recorder is not None and self.sim.time_s + 1e-9 >= self.settings.report_warmup_s:
            recorder.record(self.sim)
        self._publish_due(out.publications)
        if 0.0 < self.settings.run_duration_s <= self.sim.time_s + 1e-9:
            self._finish(out.log)
        if self.on_step is not None:
            self.on_step(Outputs(list(out.publications), list(out.log)))
            out.publications.clear()
            out.log.clear()

    def stop(self) -> None:
        """
        End the run after the physics step being made (in process: a task that is done).

        From an on_step callback the period being stepped ends there; no report is written
        (close writes it, if asked for).
        """
        self.finished = True

    def _finish(self, log: list[LogLine]) -> None:
        # The run is over: stop stepping (the servos hold), write the report once.
        self.finished = True
        log.append(LogLine('info', f'run_duration_s = {self.settings.run_duration_s:g} s of '
                           'sim time reached: the simulation stops'))
        log.extend(self.write_report_once())

    def _tick_lockstep(self, out: Outputs, gait: GaitPresence | None) -> None:
        # Wall-clock side of the lockstep: the first period needs no command (gait_node's
        # timer first fires one period after it starts), but it waits for the gait to be
        # there (so that it hears the first IMU samples, as in process); then, while
        # waiting, the clock is republished so that a gait_node started late hears it.
        lock = self.lock
        now = self.clocks.wall_ns() * 1e-9
        if lock.periods == 0:
            if gait is None or self._gait_connected(now, gait):
                self._advance_period(out)
            else:
                warning = lock.stalled(now)
                if warning:
                    out.log.append(LogLine('warning', warning))
            return
        if now - lock.last_clock_wall_s >= LOCKSTEP_REPUBLISH_S:
            out.publications.append(self._clock_publication())
        warning = lock.stalled(now)
        if warning:
            out.log.append(LogLine('warning', warning))

    def _gait_connected(self, now: float, gait: GaitPresence) -> bool:
        # A publisher of joint_commands and a subscriber of /clock and head/imu, matched
        # for LOCKSTEP_SETTLE_S (discovery finishes on both sides); without an IMU
        # subscriber, after LOCKSTEP_WARN_S anyway (a gait that reads no IMU).
        lock = self.lock
        ready = gait.command_publishers > 0 and gait.clock_subscribers > 0
        if ready and gait.imu_subscribers == 0:
            ready = now - lock.since_wall_s >= LOCKSTEP_WARN_S
        if not ready:
            lock.matched_wall_s = None
            return False
        if lock.matched_wall_s is None:
            lock.matched_wall_s = now
        return now - lock.matched_wall_s >= LOCKSTEP_SETTLE_S

    def _advance_period(self, out: Outputs) -> None:
        # Every physics step up to the end of the period, then the clock at exactly its end.
        lock = self.lock
        end_s = (lock.clock_ns + lock.period_ns) * 1e-9
        dt = self.params.dt_s
        while (self.sim.step_count + 1) * dt <= end_s + 1e-9 and not self.finished:
            self._physics_step(out)
        lock.advanced(self.clocks.wall_ns() * 1e-9)
        # The clock goes out lockstep_clock_gap_s (wall) later, not now: DDS keeps no order
        # between topics, and an IMU sample that reaches gait_node after the clock misses
        # its tick (runs then stop repeating).
        lock.clock_pending = True
        out.clock_after_gap = True

    def clock_timer(self) -> Outputs:
        """Lockstep: the gap after a period has passed; its /clock, if still pending."""
        out = Outputs()
        if self.lock.clock_pending:
            out.publications.append(self._clock_publication())
        return out

    def _clock_publication(self) -> Publication:
        self.lock.clock_pending = False
        self.lock.last_clock_wall_s = self.clocks.wall_ns() * 1e-9
        return Publication(CLOCK, self.lock.clock_ns)

    # What is due --------------------------------------------------------------------------
    def stamp_ns(self) -> int:
        """Return the stamp of a message sent now: sim time with publish_clock, else node."""
        if self.settings.publish_clock:
            return int(round(self.sim.time_s * 1e9))
        return self.clocks.node_ns()

    def _publish_due(self, pubs: list[Publication]) -> None:
        t = self.sim.time_s
        stamp = None
        if self.settings.publish_clock and not self.settings.lockstep:
            stamp = self.stamp_ns()
            pubs.append(Publication(CLOCK, stamp))
        for sample in self.imu.update(t, self.sim.imu):
            pubs.append(Publication(IMU, self._imu_stamp_ns(sample), sample))
        due_state = t + 1e-9 >= self._next['state']
        due_cam = self.settings.camera_enabled and t + 1e-9 >= self._next['camera']
        if not (due_state or due_cam):
            return
        stamp = self.stamp_ns() if stamp is None else stamp
        if due_state:
            self._next['state'] = advance(self._next['state'],
                                          1.0 / self.settings.state_rate_hz, t)
            pubs.append(Publication(STATE, stamp, StateSample.of(self.sim)))
        if due_cam:
            self._next['camera'] = advance(self._next['camera'],
                                           1.0 / self.params.camera_rate_hz, t)
            pubs.append(Publication(CAMERA, stamp, self.sim.render_camera()))

    def _imu_stamp_ns(self, sample: ImuSample) -> int:
        # Stamped with when the sample was taken (a driver's stamp), not when it is sent.
        if self.settings.publish_clock:
            return int(round(sample.t_s * 1e9))
        if self.settings.real_time:
            return int(round(self.node_time_of(sample.t_s) * 1e9))
        late_ns = int(round((self.sim.time_s - sample.t_s) * 1e9))
        return self.clocks.node_ns() - late_ns

    # Diagnostics and the report -----------------------------------------------------------
    def diagnostics(self) -> tuple[str, str, dict[str, str], int]:
        """Return /diagnostics' (level, message, key/values, stamp ns) now."""
        now = self.clocks.wall_ns()
        wall0, sim0 = self._last_diag
        wall = (now - wall0) * 1e-9
        rtf = (self.sim.time_s - sim0) / wall if wall > 0 else 0.0
        self._last_diag = (now, self.sim.time_s)
        level, message = 'ok', 'running'
        if self.holding:
            level, message = 'warn', 'no joint_commands: holding the pose'
        elif self.settings.real_time and self.behind_s > 0.0:
            level, message = 'warn', 'slower than real time'
        age = None if self.cmd_arrival_s is None else self._node_s() - self.cmd_arrival_s
        values = {
            'sim_time_s': f'{self.sim.time_s:.3f}', 'real_time_factor': f'{rtf:.2f}',
            'physics_steps': str(self.sim.step_count),
            'commands_received': str(self.received), 'commands_rejected': str(self.rejected),
            'command_age_s': 'none' if age is None else f'{age:.3f}',
            'dropped_backlog_s': f'{self.behind_s:.3f}',
        }
        if self.serial is not None:
            values['serial_bytes_in'] = str(self.serial.bytes_in)
            values['serial_bytes_out'] = str(self.serial.bytes_out)
        return level, message, values, self.stamp_ns()

    def write_report(self) -> tuple[dict[str, typing.Any] | None, list[LogLine]]:
        """
        Write report.json (snake-sim's metrics of the recorded ground truth).

        Returns (the report, the lines to log), (None, []) with nothing to report (no
        report_path, fewer than two samples). Raises OSError or ValueError from writing.
        """
        if self.recorder is None or self.recorder.n < 2:
            return None, []
        from snake_sim.evaluation.report import write_json
        sp = self.params
        if self.gait_reports:
            self.recorder.set_gait(*zip(*self.gait_reports))
        series = self.recorder.series(sp)
        wall = (self.clocks.wall_ns() - self.wall0_ns) * 1e-9
        settings = self.settings
        lockstep = settings.lockstep
        report = sim_node_report(series, sp, settings.report_warmup_s, {
            'source': 'sim_node', 'lockstep': lockstep,
            'real_time': settings.real_time, 'sim_time_s': self.sim.time_s,
            'wall_time_s': wall, 'physics_steps': self.sim.step_count,
            'commands_received': self.received, 'commands_rejected': self.rejected,
            # Real time: sim time skipped because the physics fell behind the wall clock by
            # more than MAX_BACKLOG_S (the servos then jump to the board's targets): a run
            # with any is not the real-time path it stands for.
            'dropped_backlog_s': self.behind_s,
            'gait_reports': len(self.gait_reports),
            'command_extrapolation_s': settings.command_extrapolation_s,
            'lockstep_periods': self.lock.periods if lockstep else None,
            'lockstep_period_s': self.lock.period_ns * 1e-9 if lockstep else None,
            'lockstep_late_commands': self.lock.late if lockstep else None})
        write_json(settings.report_path, report)
        return report, [LogLine('info', f'report written to {settings.report_path}')]

    def write_report_once(self) -> list[LogLine]:
        """Write the report if asked for and not written yet; return the lines to log."""
        if self.report is not None or self.recorder is None:
            return []
        try:
            report, log = self.write_report()
            self.report = report or {}
        except (OSError, ValueError) as e:
            self.report = {}
            log = [LogLine('error', f'report_path {self.settings.report_path!r}: not '
                           f'written: {e}')]
        return log

    def close(self) -> list[LogLine]:
        """Close the serial line, write the report (if asked for), close the simulation."""
        if self.serial is not None:
            self.serial.close()
            self.serial = None
        log = self.write_report_once()
        self.sim.close()
        return log

    # Helpers ------------------------------------------------------------------------------
    def _node_s(self) -> float:
        return self.clocks.node_ns() * 1e-9

    def _log(self, log: list[LogLine], text: str, key: str, period_s: float) -> None:
        # One warning per key and period on the node clock (what rclpy's
        # throttle_duration_sec did per call site).
        now_s = self._node_s()
        last = self._logged.get(key)
        if last is not None and 0.0 <= now_s - last < period_s:
            return
        self._logged[key] = now_s
        log.append(LogLine('warning', text))


def sim_node_report(series: typing.Any, sim_params: SimParams, warmup_s: float,
                    run_info: dict[str, typing.Any]) -> dict[str, typing.Any]:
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
