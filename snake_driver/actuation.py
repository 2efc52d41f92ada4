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
"""

import threading
import typing

import numpy as np
import numpy.typing as npt
from snake_driver.link import ServoLink

Vec = npt.NDArray[np.float64]
# Two commands further apart than this give no acceleration (a gap in the stream).
MAX_CURVATURE_GAP_S = 0.2


class ActuationChain:
    """
    The newest stamped command of each joint, extrapolated to a time, as angles or pulses.

    n_joints: how many joints; extrapolation_s: the window (s) within which a command is
    followed by its velocity (0.0: hold each command as it came; may be changed live);
    to_pulse: per joint, angle (rad) -> pulse (us), e.g. JointCalibration.pulse_us (default:
    none; then only angles_at is available). Joints never commanded hold their last target
    (0 at start, or what hold() set). Times are on one clock of the owner's choice (the
    link's); the owner converts stamps onto it. curvature: extrapolate with the
    acceleration of the last two commands too (the robot's chain); False: by the velocity
    alone (the simulation's ideal path, as it always was).
    """

    def __init__(self, n_joints: int, extrapolation_s: float,
                 to_pulse: typing.Sequence[typing.Callable[[float], float]] | None = None,
                 curvature: bool = False) -> None:
        """Set up at rest (every joint at 0 rad)."""
        if to_pulse is not None and len(to_pulse) != n_joints:
            raise ValueError(f'to_pulse has {len(to_pulse)} entries for {n_joints} joints')
        self.extrapolation_s = float(extrapolation_s)
        self._to_pulse = None if to_pulse is None else list(to_pulse)
        self._base = np.zeros(n_joints)
        self._vel = np.zeros(n_joints)
        self._t_cmd = np.full(n_joints, -1e9)
        self._acc = np.zeros(n_joints)
        self.curvature = bool(curvature)
        self.active = False
        # The owner's thread commands, the link's thread reads: one command at a time.
        self._lock = threading.Lock()

    @property
    def n_joints(self) -> int:
        """Return the number of joints."""
        return int(self._base.size)

    def command(self, t_s: float, positions: npt.ArrayLike,
                velocities: npt.ArrayLike | None = None,
                index: typing.Iterable[int] | None = None) -> None:
        """
        Take a command computed for time t_s (s): positions (rad), velocities (rad/s).

        velocities None or empty: hold the positions. index: the joints the values are for
        (default: every joint, in order). The caller has checked the values are finite.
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
            self.active = True

    def hold(self, positions: npt.ArrayLike) -> None:
        """Hold positions (rad, every joint) with no velocity until the next command."""
        with self._lock:
            self._base[:] = positions
            self._vel[:] = 0.0
            self._acc[:] = 0.0
            self._t_cmd[:] = -1e9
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
                return pos, vel
            pos = self._base + self._vel * np.clip(age, -ext, ext)
            vel = np.where(age <= ext, self._vel, 0.0)
        return pos, vel

    def angles_at(self, t_s: float | npt.ArrayLike) -> Vec:
        """Return every joint's target angle (rad) at t_s (s, or one time per joint)."""
        return self.targets(t_s)[0]

    def pulses_at(self, t_s: float | npt.ArrayLike) -> list[float]:
        """Return every joint's pulse (us) at t_s (s, or per joint), through the calibration."""
        if self._to_pulse is None:
            raise RuntimeError('ActuationChain: no calibration (to_pulse) to make pulses')
        return [f(float(a)) for f, a in zip(self._to_pulse, self.angles_at(t_s))]


def servo_chain(protocol: typing.Any, calibration: typing.Any, config: typing.Any,
                extrapolation_s: float,
                serial_factory: typing.Callable[..., typing.Any] | None = None,
                clock: typing.Callable[[], float] | None = None
                ) -> tuple[ServoLink, 'ActuationChain']:
    """
    Return (ServoLink, ActuationChain): the link to a controller and the chain it follows.

    What driver_node drives the robot with and the simulation drives its board model with
    (snake_sim.physics.actuation): the link starts at the calibration's neutral pulses,
    limited to its pulse limits and the servos' top speeds; the chain's window reaches
    extrapolation_s past the frames' lead (a frame is computed for when it acts), and it
    extrapolates with the commands' curvature. protocol: a snake_driver.protocols.Protocol;
    calibration: a snake_driver.calibration.Calibration; config: a LinkConfig.
    """
    kwargs: dict[str, typing.Any] = {'serial_factory': serial_factory}
    if clock is not None:
        kwargs['clock'] = clock
    link = ServoLink(protocol, calibration.channels, calibration.neutral_pulses(),
                     calibration.max_speeds_us_s(), config,
                     pulse_limits_us=calibration.pulse_limits_us(), **kwargs)
    chain = ActuationChain(len(calibration.joints), extrapolation_s + max(link.lead_s),
                           [j.pulse_us for j in calibration.joints], curvature=True)
    return link, chain
