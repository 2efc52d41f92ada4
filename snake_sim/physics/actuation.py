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
The robot's actuation chain in the simulation: the driver's own link against a board model.

    act = BoardActuation('ssc32', calibration, extrapolation_s=0.05)
    act.command(t_s, positions, velocities)      # a stamped gait command (sim time)
    pos, vel = act.targets(t_s)                  # the joint angles the servos are driven to

BoardActuation runs what driver_node runs, on the simulation's clock instead of a thread:
the ActuationChain (snake_driver.actuation) extrapolates each stamped command to the
moment a frame takes effect; the ServoLink (snake_driver.link) sends frames at the cadence
the board and baud rate allow (its frame budget), queries in the gaps, with the
protocol's quantisation and the calibration's limits; a SimulatedLine carries the bytes at
the baud rate to the board model (snake_driver.boards), which interpolates its moves as
the controller does and gives each servo's pulse, mapped back to an angle through the
calibration. The servo model (snake_sim.physics.servo_model) then moves the joints.

What only the simulation has here: the board and the line never fail, and the frames' and
the output pulses' phases against the gait's ticks are set (phase_s, pulse_phase_s), where
on the robot they are whatever they are.
"""

import typing

import numpy as np
import numpy.typing as npt
from snake_driver.actuation import actuation_timing, ActuationChain, ActuationTiming
from snake_driver.actuation import servo_chain
from snake_driver.boards import SimulatedBoard
from snake_driver.calibration import Calibration
from snake_driver.loop import link_config
from snake_driver.node_settings import DriverSettings
from snake_driver.protocols import make_protocol
from snake_driver.servos import ServoProfile
from snake_sim.physics.params import ACTUATIONS

Vec = npt.NDArray[np.float64]


class SimulatedLine:
    """
    The pyserial calls ServoLink makes, with a SimulatedBoard on the far end of the line.

    clock: the simulation's clock (s). Bytes written at clock() reach the board at the
    baud rate (the board model keeps the line's time); its replies become readable when
    their last byte is back. instant=True makes replies readable at once (for the blocking
    handshake at connect, which waits on a clock that does not move).
    """

    def __init__(self, board: SimulatedBoard, clock: typing.Callable[[], float]) -> None:
        """Connect the line to board."""
        self.board = board
        self._clock = clock
        self._rx: list[tuple[float, bytes]] = []     # (readable from, bytes)
        self.instant = False
        self.is_open = True

    def write(self, data: bytes) -> int:
        """Send data to the board at the clock's time."""
        reply = self.board.feed(bytes(data), self._clock())
        if reply:
            self._rx.append((self.board.board.reply_done_s, reply))
        return len(data)

    def _ready(self) -> list[tuple[float, bytes]]:
        now = self._clock()
        return [r for r in self._rx if self.instant or r[0] <= now]

    @property
    def in_waiting(self) -> int:
        """Return how many reply bytes have arrived."""
        return sum(len(b) for _t, b in self._ready())

    def read(self, n: int) -> bytes:
        """Return up to n bytes of the replies that have arrived."""
        ready = self._ready()
        data = b''.join(b for _t, b in ready)
        self._rx = [r for r in self._rx if r not in ready]
        out, rest = data[:n], data[n:]
        if rest:
            self._rx.insert(0, (-np.inf, rest))
        return out

    def reset_input_buffer(self) -> None:
        """Drop the replies that have arrived."""
        ready = self._ready()
        self._rx = [r for r in self._rx if r not in ready]

    def close(self) -> None:
        """Close the port (the board keeps its state)."""
        self.is_open = False


class BoardActuation:
    """
    Stamped gait commands -> the driver's chain and link -> a board model -> joint angles.

    protocol: ssc32, maestro, lsc or lx16a; calibration: the robot's (snake_driver.
    calibration); baud: 0 = the protocol's default; frame_rate_hz, extrapolation_s (the
    chain's window past the lead), query_rate_hz, readback: driver_node's parameters (None:
    its defaults); phase_s: when the link connects (and so the phase of its frames against
    the gait's ticks), sim time; step_s: the physics step; servo: the servo class the
    driver is told it drives (its compensation, driver_node's servo_class; None: none);
    pulse_phase_s: when the board's output pulses start (a PWM board's pulse train, whose
    phase against the gait's ticks is whatever it is on the robot), sim time.
    The same interface as ActuationChain: command(), targets(), hold(), active; and
    timing, what driver_node publishes on actuation/timing.
    """

    def __init__(self, protocol: str, calibration: Calibration, baud: int = 0,
                 frame_rate_hz: float | None = None, extrapolation_s: float | None = None,
                 phase_s: float = 0.0, query_rate_hz: float | None = None,
                 readback: bool | None = None, step_s: float = 1.0 / 240.0,
                 servo: ServoProfile | None = None, pulse_phase_s: float = 0.0) -> None:
        """Build the chain, the link and the board; the link connects at phase_s."""
        proto = make_protocol(protocol)
        # driver_node's settings (None: its defaults); the link is configured from them as
        # driver_node configures its own (snake_driver.loop.link_config).
        given: dict[str, typing.Any] = {
            'frame_rate_hz': frame_rate_hz, 'command_extrapolation_s': extrapolation_s,
            'query_rate_hz': query_rate_hz, 'readback': readback}
        drv = DriverSettings(port='sim', protocol=protocol,
                             baud=int(baud) or proto.default_baud,
                             **{k: v for k, v in given.items() if v is not None})
        baud = drv.baud
        extrapolation_s = drv.command_extrapolation_s
        self.calibration = calibration
        self.board = SimulatedBoard(protocol, calibration, baud=baud,
                                    pulse_phase_s=float(pulse_phase_s))
        self._t = 0.0
        self.line = SimulatedLine(self.board, self._now)
        config = link_config(drv)
        self.link, self.chain = servo_chain(proto, calibration, config, extrapolation_s,
                                            serial_factory=lambda **_kw: self.line,
                                            clock=self._now, servo=servo)
        self.timing: ActuationTiming = actuation_timing(self.link)
        self.phase_s = float(phase_s)
        self.step_s = float(step_s)
        self._connected = False
        self._wake = self.phase_s
        self._hold = np.zeros(len(calibration.joints))

    def _now(self) -> float:
        return self._t

    @property
    def active(self) -> bool:
        """Return True once a command came (as ActuationChain.active)."""
        return self.chain.active

    @property
    def extrapolation_s(self) -> float:
        """Return the extrapolation window beyond the frames' lead (s)."""
        return self.chain.extrapolation_s - max(self.link.lead_s)

    @extrapolation_s.setter
    def extrapolation_s(self, value: float) -> None:
        self.chain.extrapolation_s = float(value) + max(self.link.lead_s)

    def command(self, t_s: float, positions: npt.ArrayLike,
                velocities: npt.ArrayLike | None = None,
                index: typing.Iterable[int] | None = None,
                now_s: float | None = None) -> None:
        """
        Take a gait command computed for sim time t_s (see ActuationChain.command).

        now_s: when it arrives (default t_s); a command sent ahead of its time (the gait's
        lead) arrives before its stamp, and the frames sent until then do not know it.
        """
        self.advance(t_s if now_s is None else now_s)
        self.chain.command(t_s, positions, velocities, index)

    def hold(self, positions: npt.ArrayLike) -> None:
        """Hold positions (rad): the link eases there at the servos' top speed."""
        self.chain.hold(positions)
        self._hold = np.asarray(positions, dtype=float).copy()

    def advance(self, t_s: float) -> None:
        """Run the link (frames, queries, replies) up to sim time t_s."""
        while self._wake <= t_s:
            self._t = max(self._t, self._wake)
            if not self._connected:
                self.line.instant = True
                try:
                    if not self.link.connect_now():
                        raise RuntimeError('the simulated board did not answer the link: '
                                           f'{self.link.status().last_error}')
                finally:
                    self.line.instant = False
                self._connected = True
                self.link.follow(self.chain.pulses_at)
            self.link.poll()
            self._wake = max(self.link.wake_s(), self._t + 1e-6)
        self._t = max(self._t, t_s)

    def targets(self, t_s: float) -> tuple[Vec, Vec]:
        """
        Return (angles rad, velocities 0): the servos' targets over the step from t_s.

        The mean over the physics step [t_s, t_s + step_s] of what the board outputs
        (SimulatedBoard.step_targets: a PWM board's pulse edges fall between the steps), as
        sim_node's serial line reads its board.
        """
        self.advance(t_s + self.step_s)
        pos = np.asarray(self.board.step_targets(t_s, self.step_s), dtype=float)
        # Before the first pulse (and for a limp servo) there is no target: hold the pose.
        pos = np.where(np.isfinite(pos), pos, self._hold)
        return pos, np.zeros_like(pos)


def make_actuation(name: str, joint_names: typing.Sequence[str], extrapolation_s: float,
                   phase_s: float = 0.0, baud: int = 0, calibration_file: str = '',
                   frame_rate_hz: float | None = None,
                   step_s: float = 1.0 / 240.0, servo_class: str = 'none',
                   pulse_phase_s: float = 0.0) -> typing.Any:
    """
    Return the command path of a simulation: 'ideal' or a board's name.

    'ideal' is an ActuationChain followed at every physics step: only the simulation has
    it (no frames, no line, no board). A board name is a BoardActuation with that board's
    packaged calibration for the seed robot (driver_node's default) unless
    calibration_file names one; step_s: the physics step (s); servo_class: the servo class
    the driver's chain compensates, as driver_node's servo_class ('none': no compensation;
    SimParams.actuation_servo_class); pulse_phase_s: when a PWM board's pulses start (s).
    """
    from snake_common.validation import one_of
    one_of('actuation', name, ACTUATIONS)
    if name == 'ideal':
        return ActuationChain(len(joint_names), extrapolation_s)
    from snake_driver.calibration import default_calibration_path, load_calibration
    from snake_driver.node_settings import DEFAULT_CALIBRATIONS
    path = calibration_file or default_calibration_path(DEFAULT_CALIBRATIONS[name])
    from snake_driver.servos import profile
    return BoardActuation(name, load_calibration(path, joint_names), baud=baud,
                          frame_rate_hz=frame_rate_hz, extrapolation_s=extrapolation_s,
                          phase_s=phase_s, step_s=step_s,
                          servo=None if servo_class == 'none' else profile(servo_class),
                          pulse_phase_s=pulse_phase_s)
