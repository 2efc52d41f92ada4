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
The seek behaviour: turn toward the target, drive to it, stop at a set distance.

    b = SeekBehaviour(SeekParams())      # starts disabled: state 'idle', never drives
    b.enable(t_s)
    cmd = b.step(t_s, detection)         # a snake_seek.detector.Detection, or None
    gait.command(omega=cmd.omega, alpha=cmd.alpha, gamma=cmd.gamma)

Pure: no rclpy, no clock (time is passed in, s, any monotonic origin). One SeekCommand per
step, in the gait's own inputs (gait/command: omega rad/s, alpha rad, gamma rad; positive
gamma turns left). States:

- idle: disabled; omega 0. A node sends that stop once, on disabling, then stays silent.
- approach: the target is seen (or was, within hold_s; near_hold_s near it): gamma steers
  by the bearing averaged over bearing_window_s (a low turn_gain does most of the
  smoothing: the turn itself integrates gamma over the gait cycles), omega tapers from
  approach_omega_rad_s to slow_omega_rad_s between slow_distance_m and stop_distance_m.
- arrived: the target is within stop_distance_m: omega 0. It stays arrived (also when the
  target leaves the view, too close to see) until the target is seen beyond resume_distance_m.
- lost: no detection for hold_s (near_hold_s near the target): omega 0, gamma 0.
- search: lost for lost_timeout_s (or enabled with the target never seen): a slow turn,
  search_omega_rad_s (slow_omega_rad_s if the target was last seen within slow_distance_m)
  with gamma search_gamma_rad toward the side the target was last seen on
  (search_first_direction before anything was seen), until it is seen again.
"""

import collections
import dataclasses
import math
import typing

from snake_common.fields import field, ref, validate
from snake_gait.registry import OMEGA_MAX_RAD_S

STATES = ('idle', 'approach', 'arrived', 'lost', 'search')
THESIS_ALPHA_RAD = 0.7163        # 41.04 deg: winding angle pi/3 at kn 1, 9 segments
THESIS_OMEGA_RAD_S = 3.927       # 1.25 pi


class SeekCommand(typing.NamedTuple):
    """
    One step's gait inputs and the state that chose them.

    omega: rad/s (0 = stop); alpha: rad; gamma: rad, positive turns left; state: one of
    STATES; bearing_rad: the averaged bearing steered by (NaN when none), rad, left +;
    distance_m: the target's estimated distance (NaN when unknown), m.
    """

    omega: float
    alpha: float
    gamma: float
    state: str
    bearing_rad: float = math.nan
    distance_m: float = math.nan

    def as_gait_command(self):
        """Return {'omega', 'alpha', 'gamma'}: gait/command's names and values."""
        return {'omega': self.omega, 'alpha': self.alpha, 'gamma': self.gamma}


@dataclasses.dataclass(frozen=True)
class SeekParams:
    """
    Everything that shapes the seek behaviour; units in the names (m, s, rad, rad/s).

    stop_distance_m: stop when the target's near side is this close to the camera;
    resume_distance_m: leave 'arrived' when the target is seen farther than this;
    slow_distance_m: begin slowing down at this distance; approach_omega_rad_s,
    slow_omega_rad_s: omega far away and at the stop distance; approach_alpha_rad: the
    wave's amplitude; turn_gain: gamma per rad of bearing (rad/rad); max_gamma_rad: the
    steering limit; bearing_window_s: the bearing is averaged over this long; hold_s: keep
    approaching this long after the last detection; near_hold_s: the same once the target
    was last seen within slow_distance_m (near it, a miss is the target slipping out of the
    side of the view, not the head's swing: driving on would run past it); lost_timeout_s:
    stopped this long before searching; search_omega_rad_s, search_gamma_rad: the search
    turn; search_first_direction: +1 turn left, -1 right, when the target has never been
    seen; min_confidence: weaker detections are ignored.
    """

    stop_distance_m: float = field(0.30, "stop when the target's near side is this close to "
                                   'the camera', 'm', 0.0, 10.0, low_open=True)
    resume_distance_m: float = field(0.60, "leave 'arrived' when the target is seen farther "
                                     'than this', 'm', ref('stop_distance_m', 0.0), 100.0,
                                     low_open=True)
    slow_distance_m: float = field(1.0, 'begin slowing down at this distance', 'm',
                                   ref('stop_distance_m', 0.0), 100.0)
    approach_omega_rad_s: float = field(THESIS_OMEGA_RAD_S, 'omega far from the target',
                                        'rad/s', 0.0, OMEGA_MAX_RAD_S, low_open=True)
    slow_omega_rad_s: float = field(1.5, 'omega at the stop distance', 'rad/s', 0.0,
                                    ref('approach_omega_rad_s', OMEGA_MAX_RAD_S),
                                    low_open=True)
    approach_alpha_rad: float = field(THESIS_ALPHA_RAD, 'alpha (the wave amplitude) while '
                                      'seeking', 'rad', 0.0, math.pi / 2.0, low_open=True)
    turn_gain: float = field(0.3, 'gamma per rad of bearing', 'rad/rad', 0.0, 10.0)
    max_gamma_rad: float = field(0.35, 'largest steering gamma', 'rad', 0.0, math.pi / 2.0)
    bearing_window_s: float = field(0.3, 'the bearing is averaged over this long', 's', 0.0,
                                    30.0)
    hold_s: float = field(0.8, 'keep approaching this long after the last detection', 's',
                          0.0, 30.0)
    near_hold_s: float = field(0.2, 'hold_s once the target was last seen within '
                               'slow_distance_m (a miss there is the target leaving the '
                               'view)', 's', 0.0, 30.0)
    lost_timeout_s: float = field(1.5, 'stopped this long after losing the target before '
                                  'searching', 's', 0.0, 300.0)
    search_omega_rad_s: float = field(2.5, 'omega of the search turn', 'rad/s', 0.0,
                                      OMEGA_MAX_RAD_S)
    search_gamma_rad: float = field(0.35, 'gamma of the search turn (toward the side last '
                                    'seen)', 'rad', 0.0, math.pi / 2.0)
    search_first_direction: int = field(1, 'search turn before anything was seen: 1 left, '
                                        '-1 right', '', -1, 1, check=False)
    min_confidence: float = field(0.0, 'detections below this confidence are ignored '
                                  '(target_node publishes only found targets)', '', 0.0, 1.0)

    def __post_init__(self):
        validate(self)   # every field's type and range, from its metadata (snake_common.fields)
        if self.search_first_direction not in (-1, 1) or isinstance(
                self.search_first_direction, bool):
            raise ValueError(f'search_first_direction = {self.search_first_direction!r} is '
                             'not allowed: it must be 1 (left) or -1 (right)')

    def replace(self, **changes):
        """Return a validated copy with changes applied."""
        return dataclasses.replace(self, **changes)


class SeekBehaviour:
    """The seek state machine; step(t_s, detection) -> SeekCommand (see the module doc)."""

    def __init__(self, params=None):
        """params: a SeekParams. Starts disabled ('idle')."""
        self.params = params if params is not None else SeekParams()
        self._enabled = False
        self._reset(None)

    def _reset(self, t_s):
        # (t, bearing, distance) within the window
        self._seen: collections.deque[tuple[float, float, float]] = collections.deque()
        self._last_seen_s = None
        self._last_bearing = None
        self._last_distance = math.nan
        self._lost_since_s = t_s
        self._arrived = False
        self._gamma = 0.0
        self._t = None
        self.state = 'idle' if not self._enabled else 'search'

    @property
    def enabled(self):
        """Return True while the behaviour may drive."""
        return self._enabled

    def enable(self, t_s=None):
        """Start seeking (from scratch: nothing seen yet) at time t_s (s)."""
        self._enabled = True
        self._reset(t_s)

    def disable(self):
        """Stop seeking: state 'idle', omega 0 from the next step on."""
        self._enabled = False
        self._reset(None)

    def set_params(self, params):
        """Take new SeekParams from the next step on (the state is kept)."""
        self.params = params

    def _stop(self, state):
        self.state = state
        return SeekCommand(0.0, self.params.approach_alpha_rad, 0.0, state,
                           self._bearing(), self._last_distance)

    def _bearing(self):
        if not self._seen:
            return math.nan
        return math.fsum(b for _t, b, _d in self._seen) / len(self._seen)

    def step(self, t_s, detection=None):
        """
        Return the SeekCommand for time t_s (s) given this frame's detection.

        detection: a Detection (found or not), or None when no frame came since the last
        step. Time going backwards (a restarted clock) forgets what was seen.
        """
        p = self.params
        t_s = float(t_s)
        if self._t is not None and t_s < self._t:
            self._reset(t_s)
        self._t = t_s
        if not self._enabled:
            return self._stop('idle')
        if self._lost_since_s is None:
            self._lost_since_s = t_s
        good = (detection is not None and detection.found
                and detection.confidence >= p.min_confidence
                and math.isfinite(detection.bearing_rad))
        if good:
            self._seen.append((t_s, detection.bearing_rad, detection.distance_m))
            self._last_seen_s = t_s
            self._last_distance = detection.distance_m
        while self._seen and self._seen[0][0] < t_s - p.bearing_window_s:
            self._seen.popleft()
        if self._seen:
            self._last_bearing = self._bearing()
        near = math.isfinite(self._last_distance) and self._last_distance <= p.slow_distance_m
        hold = p.near_hold_s if near else p.hold_s
        recent = self._last_seen_s is not None and t_s - self._last_seen_s <= hold
        # The distance from the latest detections (a whole window's median lags on the way):
        # the median of the last three, or the last one if nearer (stop early, not late).
        latest = [d for _t, _b, d in list(self._seen)[-3:] if math.isfinite(d)]
        distance = min(sorted(latest)[len(latest) // 2], latest[-1]) if latest else math.nan

        if self._arrived:
            if good and distance > p.resume_distance_m:
                self._arrived = False
            else:
                return self._stop('arrived')
        if recent and math.isfinite(distance) and distance <= p.stop_distance_m:
            self._arrived = True
            return self._stop('arrived')
        if recent:
            self._lost_since_s = t_s
            bearing = self._bearing() if self._seen else self._last_bearing
            assert bearing is not None     # recent: a bearing was seen
            self._gamma = max(-p.max_gamma_rad, min(p.max_gamma_rad, p.turn_gain * bearing))
            if math.isfinite(distance) and p.slow_distance_m > p.stop_distance_m:
                w = (distance - p.stop_distance_m) / (p.slow_distance_m - p.stop_distance_m)
                w = max(0.0, min(1.0, w))
            else:
                w = 1.0
            omega = p.slow_omega_rad_s + w * (p.approach_omega_rad_s - p.slow_omega_rad_s)
            self.state = 'approach'
            return SeekCommand(omega, p.approach_alpha_rad, self._gamma, 'approach', bearing,
                               distance)
        never_seen = self._last_seen_s is None
        if not never_seen and t_s - self._lost_since_s < p.lost_timeout_s:
            return self._stop('lost')
        if never_seen or self._last_bearing is None or self._last_bearing == 0.0:
            direction = p.search_first_direction
        else:
            direction = 1 if self._last_bearing > 0.0 else -1
        self.state = 'search'
        # Lost near the target: search slowly, not to run into it before seeing it again.
        omega = min(p.search_omega_rad_s, p.slow_omega_rad_s) if near else p.search_omega_rad_s
        return SeekCommand(omega, p.approach_alpha_rad, direction * p.search_gamma_rad,
                           'search', math.nan, math.nan)
