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
seek_node's loop without ROS: enabling, yielding, the target's age, the tick and its output.

SeekLoop is configured only by SeekParams and SeekNodeSettings and driven with plain values
and times on the node clock (s): start once, target as a point arrives, other_command when
another node's gait/command is seen, set_enabled (the service and the parameter), tick at
the node's timer rate (settings.rate_hz). Each call returns a SeekOutput: the gait command
to publish (or None), the state to publish on seek/state (when it changed, or None) and the
log lines (snake_gait.loop.LogLine, already throttled on the node clock). seek_node unpacks
messages into these calls and packs what they return; the in-process seek task
(snake_sim.evaluation.seek_task) drives the same object at the same rate, so its figures are
figures of the node's own rules.
"""

import math
import typing

from snake_gait.loop import LogLine
from snake_seek.behaviour import SeekBehaviour, SeekCommand, SeekParams
from snake_seek.detector import Detection
from snake_seek.node_settings import SeekNodeSettings

GAIT_NAMES = ('omega', 'alpha', 'gamma')      # gait/command's names, in order
POINT_WARN_PERIOD_S = 2.0   # one warning per kind of refused target point in this long


class SeekOutput(typing.NamedTuple):
    """
    What one call gives the node to publish.

    command: the gait command for gait/command (omega rad/s, alpha rad, gamma rad, and the
    state that chose them), or None: publish nothing; state: the new state for seek/state,
    or None when it did not change; log: the lines for the node's logger.
    """

    command: SeekCommand | None = None
    state: str | None = None
    log: tuple[LogLine, ...] = ()


def point_detection(x: float, y: float, z: float, age_s: float,
                    timeout_s: float) -> Detection | str:
    """
    Return the Detection of a target point (optical frame, m) of age age_s, or a reason.

    A str says why the point counts as not seen: not finite, zero, or older than timeout_s
    (or stamped more than timeout_s in the future).
    """
    if not all(math.isfinite(v) for v in (x, y, z)):
        return f'target point ({x}, {y}, {z}) is not finite: counted as not seen'
    if not -timeout_s <= age_s <= timeout_s:
        return (f'target point is {age_s:.3f} s old (target_timeout_s {timeout_s:g}): counted '
                'as not seen')
    try:
        return Detection.from_point_optical((x, y, z))
    except ValueError as e:
        return f'target {e}: counted as not seen'


class SeekLoop:
    """
    seek_node's rules on plain values: enabling, yielding, target points, the tick.

    params: the SeekParams (the behaviour's); settings: seek_node's SeekNodeSettings
    (enabled, rate_hz, yield_to_others, target_timeout_s). enable_service: the service's
    name as the log lines give it (the node passes its resolved name). Times are the node
    clock's, s. It starts disabled; start applies settings.enabled.
    """

    def __init__(self, params: SeekParams, settings: SeekNodeSettings,
                 enable_service: str = 'seek/enable') -> None:
        """Build the behaviour (disabled, 'idle'); nothing has arrived yet."""
        self.behaviour = SeekBehaviour(params)
        self.settings = settings
        self.enable_service = enable_service
        self._pending: Detection | None = None    # the newest target since the last tick
        self._last_point_s: float | None = None   # node-clock arrival of the last good point
        self._last_cmd: SeekCommand | None = None
        self._stop_due = False
        self._published: str | None = None        # the state last given to publish
        self._logged: dict[str, float] = {}

    @property
    def params(self) -> SeekParams:
        """Return the SeekParams in force."""
        return typing.cast(SeekParams, self.behaviour.params)

    @property
    def enabled(self) -> bool:
        """Return True while the seek drives gait/command."""
        return bool(self.behaviour.enabled)

    @property
    def state(self) -> str:
        """Return the behaviour's state, one of snake_seek.behaviour.STATES."""
        return str(self.behaviour.state)

    @property
    def period_s(self) -> float:
        """Return the tick's period, s (1 / settings.rate_hz)."""
        return 1.0 / self.settings.rate_hz

    # Configuration ------------------------------------------------------------------------
    def start(self, now_s: float) -> SeekOutput:
        """Start at now_s (the node is up): enable if settings.enabled; the state to publish."""
        if self.settings.enabled:
            self.behaviour.enable(now_s)
        return SeekOutput(state=self._state_change(force=True))

    def set_params(self, params: SeekParams) -> None:
        """Take new (validated) SeekParams from the next tick on (the state is kept)."""
        self.behaviour.set_params(params)

    def set_settings(self, settings: SeekNodeSettings, now_s: float) -> SeekOutput:
        """Take new (validated) node settings at now_s; a change of enabled applies at once."""
        self.settings = settings
        return self.set_enabled(settings.enabled, now_s)

    def set_enabled(self, enabled: bool, now_s: float) -> SeekOutput:
        """
        Enable (from scratch: nothing seen yet) or disable at now_s; no change, no output.

        Disabled, the next tick sends one stop and the ticks after it nothing. Enabled again
        before that tick, the stop is dropped: the seek drives again from that tick.
        """
        if enabled == self.enabled:
            return SeekOutput()
        if enabled:
            self.behaviour.enable(now_s)
            self._pending = None
            self._stop_due = False
            line = LogLine('info', 'seek enabled: seek_node drives gait/command')
        else:
            self.behaviour.disable()
            self._stop_due = True
            line = LogLine('info', 'seek disabled: one stop sent, gait/command left to others')
        return SeekOutput(state=self._state_change(), log=(line,))

    # Inputs -------------------------------------------------------------------------------
    def target(self, x: float, y: float, z: float, stamp_sec: int, stamp_nanosec: int,
               now_s: float) -> SeekOutput:
        """
        Take a target point arrived at now_s: x, y, z in the optical frame (m), its stamp.

        Ignored while disabled (nothing to steer, nor a warning about a target nobody uses).
        An unstamped point (stamp 0) is taken as new on arrival; one that is not finite,
        zero, or older than target_timeout_s counts as not seen (a throttled warning says
        why). The newest good point is what the next tick steers by.
        """
        if not self.enabled:
            return SeekOutput()
        age = 0.0 if stamp_sec == 0 and stamp_nanosec == 0 else (
            now_s - (stamp_sec + stamp_nanosec * 1e-9))
        got = point_detection(x, y, z, age, self.settings.target_timeout_s)
        if isinstance(got, str):
            log: list[LogLine] = []
            if 'finite' in got or 'zero' in got:
                self._log(log, got, 'point', POINT_WARN_PERIOD_S, now_s)
            else:
                self._log(log, got + ' (is the camera clock that of this node?)', 'stale',
                          POINT_WARN_PERIOD_S, now_s)
            return SeekOutput(log=tuple(log))
        self._pending = got
        self._last_point_s = now_s
        return SeekOutput()

    def other_command(self, now_s: float) -> SeekOutput:
        """
        Yield to another node's gait/command seen at now_s (teleop_node, its deadman held).

        With yield_to_others (and enabled) the seek is disabled at once, without a stop: the
        other node drives.
        """
        if not self.enabled or not self.settings.yield_to_others:
            return SeekOutput()
        self.behaviour.disable()
        self._stop_due = False
        return SeekOutput(state=self._state_change(), log=(LogLine(
            'warning', "another node sent gait/command (teleop's deadman?): seek disabled, "
            f'the other node drives; enable again with {self.enable_service}'),))

    # The tick -----------------------------------------------------------------------------
    def tick(self, now_s: float) -> SeekOutput:
        """
        Tick: the timer fired at now_s; step the behaviour on the newest point since the last.

        Enabled: its command. Just disabled: one stop (omega 0, approach_alpha_rad, gamma
        0). Otherwise no command.
        """
        if self._stop_due:
            self._stop_due = False
            p = self.params
            return SeekOutput(SeekCommand(0.0, p.approach_alpha_rad, 0.0, self.state))
        if not self.enabled:
            return SeekOutput()
        detection, self._pending = self._pending, None
        cmd = self.behaviour.step(now_s, detection)
        self._last_cmd = cmd
        return SeekOutput(cmd, self._state_change())

    def diagnostics(self, now_s: float) -> tuple[str, dict[str, str]]:
        """Return /diagnostics' message and key/values at now_s (the state, the target's age)."""
        cmd = self._last_cmd
        age = None if self._last_point_s is None else now_s - self._last_point_s
        values = {
            'enabled': str(self.enabled).lower(), 'state': self.state,
            'target_age_s': 'none' if age is None else f'{age:.2f}',
            'bearing_deg': ('none' if cmd is None or not math.isfinite(cmd.bearing_rad)
                            else f'{math.degrees(cmd.bearing_rad):.1f}'),
            'distance_m': ('none' if cmd is None or not math.isfinite(cmd.distance_m)
                           else f'{cmd.distance_m:.2f}'),
        }
        if cmd is not None and self.enabled:
            values.update(omega=f'{cmd.omega:.3f}', gamma=f'{cmd.gamma:.3f}')
        return self.state, values

    def _state_change(self, force: bool = False) -> str | None:
        state = self.state
        if state == self._published and not force:
            return None
        self._published = state
        return state

    def _log(self, log: list[LogLine], text: str, key: str, period_s: float,
             now_s: float) -> None:
        # One warning per key and period on the node clock (as snake_gait.loop does).
        last = self._logged.get(key)
        if last is not None and 0.0 <= now_s - last < period_s:
            return
        self._logged[key] = now_s
        log.append(LogLine('warning', text))
