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
The actuation chain: stamped joint commands in, the pulses of each servo frame out.

One chain for the robot and the simulation. The gait stamps each command with the time
it computed it for and sends positions and velocities. The link (snake_driver.link) sends
frames at the cadence its board and baud rate allow (frame_budget); for each frame it asks
the chain for the pulses at the moment the frame takes effect:

    t_effect = t_send + line time of the frame + the board's latency + the move time

(a timed move ends its interpolation then; a board without move times, the Maestro, sets
the pulse as soon as the frame is in). The chain extrapolates the newest command of each
joint by its velocity to that moment, within a bounded window (a command older than the
window is held, never run away with), and maps the angle to a pulse through the
calibration. The link keeps the result inside the calibration limits, on the protocol's
grid and within the servo's speed.

So the board's output follows the gait's trajectory with no lag of its own and whatever
the phase between the gait's ticks and the link's frames: the frame is computed for when
it acts, not for when the newest command happened to arrive. driver_node feeds the chain
from joint_commands; sim_node and the in-process pipeline feed the same chain and run the
same link against a simulated board (snake_sim.physics.actuation).

Extrapolating by velocity and curvature over the lead (40 ms on an SSC-32 at 115200 baud,
0.12 s on an LSC board at 9600, plus up to a tick) is close for the gait's fundamental but
multiplies what the head correction learns at its higher harmonics: at 6 Hz 2 to 3.5 times
40 to 60 ms ahead, 12 times with 120 deg of phase error 0.12 s ahead (where the learning
diverged on an LSC board). So the gait sends its
commands ahead by the lead the driver reports (ActuationTiming, on actuation/timing), and
the chain interpolates between the two commands around each frame's time of effect
(cubic Hermite on positions and velocities), extrapolating only past the newest.

For the servo class it drives (snake_driver.servos) the chain adds the backlash inverse:
half the play plus half the deadband in the direction each target moves, so the joint, not
the motor, is where the gait asked on both sides of a reversal.
"""

import threading
import typing

import numpy as np
import numpy.typing as npt
from snake_driver.link import ServoLink
from snake_driver.servos import play_compensation_rad, ServoProfile

Vec = npt.NDArray[np.float64]
# Two commands further apart than this give no acceleration (a gap in the stream).
MAX_CURVATURE_GAP_S = 0.2
# Commands the robot's chain keeps for interpolation (at 50 Hz, 0.16 s: more than any
# board's lead plus a tick).
HISTORY = 8
# The backlash inverse's offset ramps in with the target's speed up to this (rad/s): a
# still joint gets none (it stays where it is, inside its play), and a reversal moves the
# offset over a few ms (at the thesis gait 0.1 rad/s is 6 ms from the turning point), not
# in one step that would jerk a joint whose play is taken up by its load.
PLAY_SPEED_RAD_S = 0.1


class ActuationTiming(typing.NamedTuple):
    """
    What a command path tells the gait about itself (driver_node's actuation/timing).

    lead_s: a frame acts this long after it is sent (the largest of the channels'), so
    the gait sends each command at least this far ahead (plus a tick); frame_period_s: the
    frames' period (no harmonic above half the frame rate reaches the servos).
    """

    lead_s: float
    frame_period_s: float


class ActuationChain:
    """
    The newest stamped command of each joint, extrapolated to a time, as angles or pulses.

    n_joints: how many joints; extrapolation_s: the window (s) within which a command is
    followed by its velocity (0.0: hold each command as it came; may be changed live);
    to_pulse: per joint, angle (rad) -> pulse (us), e.g. JointCalibration.pulse_us (default:
    none; then only angles_at is available). Joints never commanded hold their last target
    (0 at start, or what hold() set). Times are on one clock of the owner's choice (the
    link's); the owner converts stamps onto it. curvature: extrapolate with the
    acceleration of the last two commands too, and interpolate between the last HISTORY
    commands for a time before the newest (the robot's chain); False: by the velocity
    alone (the simulation's ideal path, as it always was). play_rad: per joint (or one for
    all), the backlash inverse's offset in the direction of motion added to every pulse
    (0: none; snake_driver.servos.play_compensation_rad).
    """

    def __init__(self, n_joints: int, extrapolation_s: float,
                 to_pulse: typing.Sequence[typing.Callable[[float], float]] | None = None,
                 curvature: bool = False, play_rad: float | npt.ArrayLike = 0.0) -> None:
        """Set up at rest (every joint at 0 rad)."""
        if to_pulse is not None and len(to_pulse) != n_joints:
            raise ValueError(f'to_pulse has {len(to_pulse)} entries for {n_joints} joints')
        self.extrapolation_s = float(extrapolation_s)
        self._to_pulse = None if to_pulse is None else list(to_pulse)
        self._base = np.zeros(n_joints)
        self._vel = np.zeros(n_joints)
        self._t_cmd = np.full(n_joints, -1e9)
        self._acc = np.zeros(n_joints)
        # The robot's chain keeps the last few commands: a frame that acts before the newest
        # command's stamp (the gait sends its commands ahead, by the path's lead) is
        # interpolated between the two commands around it instead of extrapolated.
        self._hist_t = np.full((HISTORY, n_joints), -1e9)
        self._hist_p = np.zeros((HISTORY, n_joints))
        self._hist_v = np.zeros((HISTORY, n_joints))
        self.curvature = bool(curvature)
        self.play_rad = np.broadcast_to(np.asarray(play_rad, dtype=float), (n_joints,)).copy()
        if not (np.all(np.isfinite(self.play_rad)) and np.all(self.play_rad >= 0.0)):
            raise ValueError(f'play_rad must be finite and >= 0, got {play_rad!r}')
        self.active = False
        # The owner's thread commands, the link's thread reads: one command at a time.
        self._lock = threading.Lock()

    @property
    def n_joints(self) -> int:
        """Return the number of joints."""
        return int(self._base.size)

    def command(self, t_s: float, positions: npt.ArrayLike,
                velocities: npt.ArrayLike | None = None,
                index: typing.Iterable[int] | None = None,
                now_s: float | None = None) -> None:
        """
        Take a command computed for time t_s (s): positions (rad), velocities (rad/s).

        velocities None or empty: hold the positions. index: the joints the values are for
        (default: every joint, in order). The caller has checked the values are finite.
        now_s: when it arrived (the chain has no use for it; a simulated board runs its
        link up to then, snake_sim.physics.actuation).
        """
        idx: slice | list[int] = slice(None) if index is None else list(index)
        vel = None if velocities is None else np.asarray(velocities, dtype=float)
        with self._lock:
            new_vel = np.zeros_like(self._vel[idx]) if vel is None or vel.size == 0 else vel
            if self.curvature:
                # The acceleration from this command's velocity and the last one's: a frame
                # may act 0.1 s or more after the newest command (a slow line), where a
                # straight line misses a wave's curvature.
                gap = t_s - self._t_cmd[idx]
                ok = (gap > 1e-4) & (gap <= MAX_CURVATURE_GAP_S)
                acc = np.where(ok, (new_vel - self._vel[idx]) / np.where(ok, gap, 1.0), 0.0)
                self._acc[idx] = acc
            self._base[idx] = positions
            self._vel[idx] = new_vel
            self._t_cmd[idx] = t_s
            if self.curvature:
                for h in (self._hist_t, self._hist_p, self._hist_v):
                    h[:-1, idx] = h[1:, idx]
                self._hist_t[-1, idx] = t_s
                self._hist_p[-1, idx] = self._base[idx]
                self._hist_v[-1, idx] = new_vel
            self.active = True

    def hold(self, positions: npt.ArrayLike) -> None:
        """Hold positions (rad, every joint) with no velocity until the next command."""
        with self._lock:
            self._base[:] = positions
            self._vel[:] = 0.0
            self._acc[:] = 0.0
            self._t_cmd[:] = -1e9
            self._hist_t[:] = -1e9
            self.active = False

    def targets(self, t_s: float | npt.ArrayLike) -> tuple[Vec, Vec]:
        """Return (positions rad, velocities rad/s) of every joint at t_s (s, or per joint)."""
        ext = self.extrapolation_s
        with self._lock:
            age = np.asarray(t_s, dtype=float) - self._t_cmd
            if self.curvature:
                tau = np.clip(age, -ext, ext)
                pos = self._base + (self._vel + 0.5 * self._acc * tau) * tau
                vel = np.where(age <= ext, self._vel + self._acc * tau, 0.0)
                if np.any(age < 0.0):
                    pos, vel = self._between(np.broadcast_to(np.asarray(t_s, dtype=float),
                                                             age.shape), pos, vel)
                return pos, vel
            pos = self._base + self._vel * np.clip(age, -ext, ext)
            vel = np.where(age <= ext, self._vel, 0.0)
        return pos, vel

    def _between(self, t: Vec, pos: Vec, vel: Vec) -> tuple[Vec, Vec]:
        # Cubic Hermite between the two commands around t (positions and velocities at both
        # ends): exact to the fourth order in the gap, where extrapolating a command by
        # velocity and curvature over the path's lead (tens of ms) is only to the third and
        # inflates the learned correction's high harmonics several times.
        ht, hp, hv = self._hist_t, self._hist_p, self._hist_v
        k = (ht <= t).sum(axis=0) - 1           # the last command at or before t, per joint
        cols = np.flatnonzero((k >= 0) & (k < HISTORY - 1))
        if cols.size == 0:
            return pos, vel
        k = k[cols]
        t0, t1 = ht[k, cols], ht[k + 1, cols]
        h = t1 - t0
        ok = (h > 1e-6) & (h <= MAX_CURVATURE_GAP_S)
        cols, k, t0, h = cols[ok], k[ok], t0[ok], h[ok]
        if cols.size == 0:
            return pos, vel
        s = (t[cols] - t0) / h
        p0, p1 = hp[k, cols], hp[k + 1, cols]
        m0, m1 = hv[k, cols] * h, hv[k + 1, cols] * h
        s2, s3 = s * s, s * s * s
        pos = pos.copy()
        vel = vel.copy()
        pos[cols] = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0
                     + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1)
        vel[cols] = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0
                     + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1) / h
        return pos, vel

    def angles_at(self, t_s: float | npt.ArrayLike) -> Vec:
        """Return every joint's target angle (rad) at t_s (s, or one time per joint)."""
        return self.targets(t_s)[0]

    def pulses_at(self, t_s: float | npt.ArrayLike) -> list[float]:
        """Return every joint's pulse (us) at t_s (s, or per joint), through the calibration."""
        if self._to_pulse is None:
            raise RuntimeError('ActuationChain: no calibration (to_pulse) to make pulses')
        pos, vel = self.targets(t_s)
        if self.play_rad.any():
            pos = pos + self.play_rad * np.clip(vel / PLAY_SPEED_RAD_S, -1.0, 1.0)
        return [f(float(a)) for f, a in zip(self._to_pulse, pos)]


def servo_chain(protocol: typing.Any, calibration: typing.Any, config: typing.Any,
                extrapolation_s: float,
                serial_factory: typing.Callable[..., typing.Any] | None = None,
                clock: typing.Callable[[], float] | None = None,
                servo: ServoProfile | None = None
                ) -> tuple[ServoLink, 'ActuationChain']:
    """
    Return (ServoLink, ActuationChain): the link to a controller and the chain it follows.

    What driver_node drives the robot with and the simulation drives its board model with
    (snake_sim.physics.actuation): the link starts at the calibration's neutral pulses,
    limited to its pulse limits and the servos' top speeds; the chain's window reaches
    extrapolation_s past the frames' lead (a frame is computed for when it acts), and it
    extrapolates with the commands' curvature. protocol: a snake_driver.protocols.Protocol;
    calibration: a snake_driver.calibration.Calibration; config: a LinkConfig; servo: the
    servo class driven (snake_driver.servos), whose backlash inverse the chain adds (None:
    unknown, no compensation).
    """
    kwargs: dict[str, typing.Any] = {'serial_factory': serial_factory}
    if clock is not None:
        kwargs['clock'] = clock
    link = ServoLink(protocol, calibration.channels, calibration.neutral_pulses(),
                     calibration.max_speeds_us_s(), config,
                     pulse_limits_us=calibration.pulse_limits_us(), **kwargs)
    chain = ActuationChain(len(calibration.joints), extrapolation_s + max(link.lead_s),
                           [j.pulse_us for j in calibration.joints], curvature=True,
                           play_rad=0.0 if servo is None else play_compensation_rad(servo))
    return link, chain


def actuation_timing(link: ServoLink) -> ActuationTiming:
    """Return the ActuationTiming of a link: its frames' largest lead and their period."""
    return ActuationTiming(float(max(link.lead_s)), float(link.frame_period_s))
