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
The tuned and the feedback head corrections, and the head-IMU travel-direction estimate.

tuned: (g, h) interpolated live for the current alpha and |omega| from a table that
snake-tune writes (config/head_correction_table.yaml by default).
Without a table for this robot tuned falls back to the kinematic correction and says so.
feedback: the tuned (or kinematic) feed-forward plus a per-phase feed-forward on joint 1
learned from the head gyro over past cycles (PhaseLearner: repetitive control on harmonics
of the gait phase, the IMU's delay compensated in phase; docs/gait.md).
TravelDirection: the direction of travel from the head's yaw, for the heading hold.
"""

import bisect
import cmath
import math
import typing

import numpy as np

from snake_common.resources import resolve
from snake_gait.correction_tables import read_table, table_for
from snake_gait.corrections import GaitState, KinematicCorrection, Samples

if typing.TYPE_CHECKING:
    from snake_gait.params import GaitParams

TABLE_NAME = 'head_correction_table.yaml'
TWO_PI = 2.0 * math.pi
INV_TWO_PI = 1.0 / TWO_PI
_TABLES: dict[str, 'CorrectionTable'] = {}
Grid = typing.Sequence[typing.Sequence[float]]


class CorrectionTable:
    """(g, h) on a grid of alpha (rad) and omega (rad/s); bilinear, clamped at the edges."""

    def __init__(self, alpha_rad: typing.Sequence[float], omega_rad_s: typing.Sequence[float],
                 g: Grid, h: Grid, meta: dict[str, typing.Any] | None = None,
                 turn_k: Grid | None = None, turn_h: Grid | None = None,
                 third_k: Grid | None = None, third_h: Grid | None = None) -> None:
        """
        Build from grid vectors and 2-D lists g[i][j], h[i][j] (alpha i, omega j).

        turn_k, turn_h, third_k, third_h: optional grids of the harmonic terms (same shape);
        None = no such term.
        """
        self.alpha = [float(a) for a in alpha_rad]
        self.omega = [float(w) for w in omega_rad_s]
        self.g = np.asarray(g, dtype=float)
        self.h = np.asarray(h, dtype=float)
        self._g = self.g.tolist()     # nested lists: a lookup per tick stays cheap
        self._h = self.h.tolist()
        self.meta = dict(meta or {})
        shape = (len(self.alpha), len(self.omega))
        for name, grid in (('alpha_rad', self.alpha), ('omega_rad_s', self.omega)):
            if not grid or any(b <= a for a, b in zip(grid, grid[1:])) or \
                    not all(math.isfinite(x) for x in grid):
                raise ValueError(f'correction table: {name} must be a non-empty, strictly '
                                 f'increasing list of finite numbers (got {grid})')
        grids = [('g', self.g), ('h', self.h)]
        self.terms: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name, kk, hh in (('turn', turn_k, turn_h), ('third', third_k, third_h)):
            if kk is not None and hh is not None:
                self.terms[name] = (np.asarray(kk, dtype=float), np.asarray(hh, dtype=float))
                grids += [(f'{name}_k', self.terms[name][0]), (f'{name}_h', self.terms[name][1])]
        for name, arr in grids:
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                raise ValueError(f'correction table: {name} must be a {shape[0]} x {shape[1]} '
                                 'grid of finite numbers (rows alpha, columns omega)')
        self._terms = {name: (kk.tolist(), hh.tolist()) for name, (kk, hh) in self.terms.items()}

    @classmethod
    def load(cls, path: str) -> 'CorrectionTable':
        """Read a table written by snake-tune; raises ValueError naming the file and the key."""
        data = read_table(path)
        missing = [k for k in ('alpha_rad', 'omega_rad_s', 'g', 'h') if k not in data]
        if missing:
            raise ValueError(f'{path}: missing key(s) {missing}')
        for key in ('beta_rad', 'kn', 'n_segments'):
            value = data.get(key)
            if value is not None and (isinstance(value, bool) or
                                      not isinstance(value, (int, float)) or
                                      not math.isfinite(value)):
                raise ValueError(f'{path}: {key} = {value!r} is not allowed: it must be a '
                                 'finite number')
        try:
            return cls(data['alpha_rad'], data['omega_rad_s'], data['g'], data['h'],
                       {k: v for k, v in data.items() if k not in ('g', 'h')},
                       data.get('turn_k'), data.get('turn_h'), data.get('third_k'),
                       data.get('third_h'))
        except (TypeError, ValueError) as e:
            raise ValueError(f'{path}: {e}') from None

    def lookup(self, alpha: float, omega: float) -> tuple[float, float]:
        """Return (g, h) for alpha (rad) and omega (rad/s; its magnitude is used)."""
        return self._interp(self._g, self._h, alpha, omega)

    def lookup_term(self, name: str, alpha: float, omega: float) -> tuple[float, float]:
        """Return the (k, h) of harmonic term name ('turn', 'third'); (0, 0) if absent."""
        if name not in self._terms:
            return 0.0, 0.0
        return self._interp(*self._terms[name], alpha, omega)

    def _interp(self, grid_a: list[list[float]], grid_b: list[list[float]], alpha: float,
                omega: float) -> tuple[float, float]:
        i, fa = _cell(self.alpha, alpha)
        j, fw = _cell(self.omega, abs(omega))

        def bilinear(arr: list[list[float]]) -> float:
            a0 = arr[i][j] * (1 - fw) + arr[i][j + 1] * fw if fw else arr[i][j]
            if not fa:
                return a0
            a1 = arr[i + 1][j] * (1 - fw) + arr[i + 1][j + 1] * fw if fw else arr[i + 1][j]
            return a0 * (1 - fa) + a1 * fa

        return float(bilinear(grid_a)), float(bilinear(grid_b))


def _cell(grid: list[float], x: float) -> tuple[int, float]:
    if len(grid) == 1 or x <= grid[0]:
        return 0, 0.0
    if x >= grid[-1]:
        return len(grid) - 1, 0.0
    k = bisect.bisect_right(grid, x) - 1
    return k, (x - grid[k]) / (grid[k + 1] - grid[k])


def load_table(path_or_empty: str) -> CorrectionTable:
    """Return the CorrectionTable at path (or the packaged one), cached by path."""
    path = resolve(path_or_empty, TABLE_NAME)
    if path not in _TABLES:
        _TABLES[path] = CorrectionTable.load(path)
    return _TABLES[path]


class TunedCorrection:
    """
    (g, h) from the tuned table for the current alpha and omega.

    Without a table for this robot (the packaged table tuned for another beta, or none at
    all) it falls back to the kinematic correction and says so in note (one line, logged by
    gait_node at start). A table named in correction_table must exist and match the gait:
    that is a configuration error, raised as ValueError or FileNotFoundError.
    """

    def __init__(self, params: 'GaitParams') -> None:
        self.table: CorrectionTable | None = None
        self.note: str | None = None
        path = table_for(params)
        if path is None:
            table = None
            why = (f'no packaged tuned table for n_segments {params.n_segments}, kn '
                   f'{params.kn:g} (beta = {params.beta_rad:.4f} rad)')
        else:
            try:
                table = load_table(path)
            except FileNotFoundError as e:
                if params.correction_table:
                    raise
                table, why = None, f'no tuned table ({e})'
        if table is not None:
            beta = table.meta.get('beta_rad')
            if beta is not None and abs(float(beta) - params.beta_rad) > 1e-6:
                if params.correction_table:
                    raise ValueError(
                        f'correction table was tuned for beta = {float(beta):.4f} rad, the '
                        f'gait has beta = {params.beta_rad:.4f} rad: run snake-tune for this '
                        'gait')
                why = (f'the packaged tuned table is for beta = {float(beta):.4f} rad '
                       f'(n_segments {table.meta.get("n_segments", "?")}), this robot has '
                       f'beta = {params.beta_rad:.4f} rad (n_segments {params.n_segments}, '
                       f'kn {params.kn:g})')
                table = None
        if table is None:
            self._fallback = KinematicCorrection(params)
            g, h = self._fallback.gains(None)
            self.note = (f'head_correction {params.head_correction}: {why}; using the kinematic '
                         f'correction g = {g:g}, h = {h:.3f} instead (run snake-tune --table '
                         'for this robot)')
        self.table = table
        self._key: tuple[float, float] | None = None
        self._cached = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))

    def _lookup(self, state: GaitState) -> tuple[tuple[float, float], tuple[float, float],
                                                 tuple[float, float]]:
        if self.table is None:
            return self._fallback.gains(state), (0.0, 0.0), (0.0, 0.0)
        # alpha and omega are steady most of the time: look the table up once per change.
        key = (state.alpha, abs(state.omega))
        if key != self._key:
            self._key = key
            self._cached = (self.table.lookup(*key), self.table.lookup_term('turn', *key),
                            self.table.lookup_term('third', *key))
        return self._cached

    def gains(self, state: GaitState) -> tuple[float, float]:
        return self._lookup(state)[0]

    def turn_gains(self, state: GaitState) -> tuple[float, float]:
        return self._lookup(state)[1]

    def third_gains(self, state: GaitState) -> tuple[float, float]:
        return self._lookup(state)[2]

    def trim(self, state: GaitState, sensors: Samples) -> float:
        return 0.0


class TravelDirection:
    """
    Direction of travel from the head's yaw: its mean over the last whole gait cycle.

    update(phase_total, yaw) with the unwrapped total phase (rad, growing) and the head's yaw
    (rad). estimate() returns None until two whole cycles have been seen. The mean over a
    cycle is a difference of the running integral of yaw over phase (trapezoids), found by
    bisection, so a tick costs O(log n) whatever the rate.
    """

    def __init__(self) -> None:
        """Start empty."""
        self._last_yaw = 0.0
        self.reset()

    def reset(self) -> None:
        """Forget the history (after a stop, or a jump of the phase)."""
        self._ph: list[float] = []      # total phase of each sample, rad, increasing
        self._cum: list[float] = []     # integral of yaw over phase up to each sample, rad^2
        self._unwrapped: float | None = None

    def update(self, phase_total: float, yaw: float) -> None:
        if self._unwrapped is None:
            self._unwrapped = yaw
        else:
            self._unwrapped += math.remainder(yaw - self._unwrapped, 2.0 * math.pi)
        if self._ph and phase_total < self._ph[-1]:
            unwrapped = self._unwrapped
            self.reset()            # the phase went back: a new history
            self._unwrapped = unwrapped
        if not self._ph:
            self._ph.append(phase_total)
            self._cum.append(0.0)
            self._last_yaw = self._unwrapped
            return
        dph = phase_total - self._ph[-1]
        self._cum.append(self._cum[-1] + 0.5 * (self._unwrapped + self._last_yaw) * dph)
        self._ph.append(phase_total)
        self._last_yaw = self._unwrapped
        # Keep a little over two cycles; trim in blocks so appends stay cheap.
        if len(self._ph) > 64 and self._ph[32] < phase_total - 4.5 * math.pi:
            del self._ph[:32]
            del self._cum[:32]

    def _integral_at(self, phase: float) -> float:
        k = bisect.bisect_left(self._ph, phase)
        if k == 0:
            return self._cum[0]
        p0, p1 = self._ph[k - 1], self._ph[k]
        f = (phase - p0) / (p1 - p0) if p1 > p0 else 0.0
        return self._cum[k - 1] + f * (self._cum[k] - self._cum[k - 1])

    def estimate(self) -> float | None:
        if len(self._ph) < 4 or self._ph[-1] - self._ph[0] < 4.0 * math.pi:
            return None
        end = self._ph[-1]
        c0 = self._integral_at(end - 4.0 * math.pi)
        c1 = self._integral_at(end - 2.0 * math.pi)
        recent = (self._cum[-1] - c1) / (2.0 * math.pi)
        older = (c1 - c0) / (2.0 * math.pi)
        # Each mean belongs to the middle of its cycle; extrapolate to now (half a cycle on).
        return recent + 0.5 * (recent - older)


class PhaseLearner:
    """
    A per-phase feed-forward on joint 1 learned from the head's yaw rate (repetitive control).

    The head's residual swing is periodic in the gait phase, so it is cancelled harmonic by
    harmonic: each gyro sample r, taken age_s before the tick, is demodulated against
    e^(-i k theta) at the phase theta the gait had when the sample was taken (the phase now
    less omega age_s: learning runs only while omega is steady, so that is exact to 1e-4
    rad, and it compensates the delivery delay), weighted by the phase it covers, so that a
    gait cycle sums to the Fourier coefficient R_k of the yaw rate (its running mean
    removed first). Each coefficient of the correction
    u(theta) = a * sum_k Re(V_k e^(i k theta)) then moves by -mu R_k / (a P_k) per cycle,
    with the plant model P_k = i k omega e^(-i k omega tau) (joint-1 angle to head yaw rate,
    with lag tau); mu well below 1 keeps it stable for a model phase error up to about 60 deg
    (the update is a contraction while |1 - mu e^(i phi)| < 1). There is no k = 0 term, so a
    constant gyro bias does not enter.

    The coefficients are per unit winding angle a (the correction scales with alpha at once,
    and vanishes with it), and kept in bins of |omega| (OMEGA_BIN_RAD_S apart, separately for
    forward and backward), blended linearly between the two nearest bins: a change of omega
    never makes the correction jump, and returning to a gait finds what was learned there.
    Learning pauses while |omega| is below MIN_OMEGA_RAD_S or omega or alpha are changing.
    The learned amplitude (the sum of the harmonics' amplitudes) is bounded by max_rad.

    max_harmonic_hz: no harmonic at or above this frequency is learned or applied (it is
    held for a slower gait): a correction above half the command path's frame rate reaches
    the servos as an alias of itself (inf: no limit; reset_gains after a change).
    """

    OMEGA_BIN_RAD_S = 0.5
    MIN_OMEGA_RAD_S = 0.3
    STEADY_RATE = 0.05          # |d omega / dt| (rad/s^2) and |d alpha / dt| (rad/s) limits

    def __init__(self, harmonics: int, rate: float, lag_s: float, max_rad: float) -> None:
        """Learn harmonics 1 .. harmonics at rate mu per cycle; plant lag s; bound rad."""
        self.k = tuple(range(1, harmonics + 1))
        self.mu = rate
        self.lag_s = lag_s
        self.max_rad = max_rad
        self.max_harmonic_hz = math.inf
        # (direction, bin index) -> list of complex V_k
        self.bins: dict[tuple[int, int], list[complex]] = {}
        self.time_s = 0.0
        self._phase_total = 0.0
        self._last_phase: float | None = None
        self._last_sample_ph: float | None = None
        self._dc: float | None = None           # running mean of the gyro rate, rad/s
        self._prev: tuple[float, float] | None = None   # (omega, alpha) of the previous tick
        self._gain_key: tuple[float, float] | None = None
        self._gain: list[complex] = []
        self._none = [0j] * harmonics
        self.dropped = 0        # learning updates refused as not finite

    def reset_gains(self) -> None:
        """Recompute the per-harmonic gains at the next learning tick (a setting changed)."""
        self._gain_key = None

    def harmonics_at(self, omega: float) -> int:
        """Return how many harmonics (1 .. n) are below max_harmonic_hz at omega (rad/s)."""
        if self.max_harmonic_hz == math.inf or omega == 0.0:
            return len(self.k)
        below = math.ceil(self.max_harmonic_hz * TWO_PI / abs(omega)) - 1
        return max(0, min(len(self.k), below))

    def adopt(self, other: 'PhaseLearner') -> None:
        """Take over what another learner has learned (a change of settings, no jump)."""
        self.bins = {key: list(v) for key, v in other.bins.items()}
        if len(self.k) != len(other.k):
            n = len(self.k)
            self.bins = {key: (v + [0j] * n)[:n] for key, v in self.bins.items()}

    def _where(self, omega: float) -> tuple[tuple[int, int], tuple[int, int], float]:
        x = abs(omega) / self.OMEGA_BIN_RAD_S
        i = int(x)
        d = 1 if omega >= 0.0 else -1
        return (d, i), (d, i + 1), x - i

    def _coeffs(self, key: tuple[int, int]) -> list[complex]:
        v = self.bins.get(key)
        if v is None:
            v = self.bins[key] = [0j] * len(self.k)
        return v

    def step(self, state: GaitState, sensors: Samples) -> tuple[float, float]:
        """Advance one tick (GaitState), learn from sensors (HeadSensors); return (u, u_rate)."""
        omega, a, phase, dt = state.omega, state.a, state.phase, state.dt
        self.time_s += dt
        if self._last_phase is None:
            self._phase_total = phase     # total and wrapped phase agree mod 2 pi
        else:
            self._phase_total += math.remainder(phase - self._last_phase, TWO_PI)
        self._last_phase = phase
        prev, self._prev = self._prev, (omega, state.alpha)
        tol = self.STEADY_RATE * dt
        steady = (prev is not None and dt > 0.0 and abs(omega) >= self.MIN_OMEGA_RAD_S
                  and abs(omega - prev[0]) <= tol and abs(state.alpha - prev[1]) <= tol
                  and a > 1e-3)
        x = abs(omega) / self.OMEGA_BIN_RAD_S
        i = int(x)
        d = 1 if omega >= 0.0 else -1
        lo, hi, f = (d, i), (d, i + 1), x - i
        if steady:
            if sensors:
                self._learn(sensors, omega, a, lo, hi, f)
        else:
            self._last_sample_ph = None
        bins = self.bins
        v_lo = bins.get(lo)
        v_hi = bins.get(hi)
        if v_lo is None and v_hi is None:
            return 0.0, 0.0
        v_lo = v_lo or self._none
        v_hi = v_hi or self._none
        n = self.harmonics_at(omega)
        if n < len(self.k):
            v_lo, v_hi = v_lo[:n], v_hi[:n]
        z1 = cmath.exp(1j * phase)
        z = z1
        u = du = mag = 0.0
        k = 1.0
        f0 = 1.0 - f
        for c_lo, c_hi in zip(v_lo, v_hi):
            c = c_lo * f0 + c_hi * f
            mag += abs(c)
            w = c * z
            u += w.real
            du -= k * w.imag
            z *= z1
            k += 1.0
        if a * mag > self.max_rad:
            # Bound the learned amplitude (the sum of the harmonics' amplitudes) and keep
            # the stored coefficients at the bound, so that learning does not wind up.
            scale = self.max_rad / (a * mag)
            u *= scale
            du *= scale
            for key in (lo, hi):
                v = bins.get(key)
                if v is not None:
                    v[:n] = [c * scale for c in v[:n]]
        return a * u, a * omega * du

    def _learn(self, sensors: Samples, omega: float, a: float, lo: tuple[int, int],
               hi: tuple[int, int], f: float) -> None:
        if self._gain_key != (omega, a):
            self._gain_key = (omega, a)
            # -mu / (a P_k), P_k = i k omega e^(-i k omega tau)
            lag = self.lag_s
            n = self.harmonics_at(omega)
            # A harmonic the path cannot carry is not learned (its gain 0: held as it is).
            self._gain = [-self.mu / (a * 1j * k * omega * cmath.exp(-1j * k * omega * lag))
                          if k <= n else 0j for k in self.k]
        gain = self._gain
        now_ph = self._phase_total
        dc = self._dc
        last = self._last_sample_ph
        # The tick's samples are summed into one update per harmonic (the cost per sample is
        # a complex multiply-add per harmonic).
        acc = None
        for s in sensors:
            # The gait's phase when the sample was taken. Learning runs only while omega is
            # steady (within STEADY_RATE), so that is the phase now less omega times the
            # sample's age, to within STEADY_RATE age^2 / 2 (1e-4 rad at 60 ms).
            ph = now_ph - omega * s.age_s
            if last is None:
                last = ph
                continue
            w = abs(ph - last) * INV_TWO_PI
            last = ph
            if w <= 0.0 or w > 0.1:
                continue            # a repeated sample or a gap: nothing to weigh it by
            # Remove the rate's running mean over about a cycle (a constant gyro bias, a
            # steady turn) first: a k >= 1 harmonic sums it to zero only over whole cycles,
            # and per sample it would make the coefficients ripple.
            rate = s.yaw_rate_rad_s
            if dc is None:
                dc = rate
            dc += (rate - dc) * w
            zc = cmath.exp(-1j * ph)
            z = (2.0 * (rate - dc) * w) * zc
            if acc is None:
                acc = []
                for _ in gain:
                    acc.append(z)
                    z *= zc
            else:
                for i in range(len(acc)):
                    acc[i] += z
                    z *= zc
        self._last_sample_ph = last
        if acc is None:
            return
        # No non-finite update enters the learned state: finite but extreme rates can
        # overflow on the way (1e308 - (-1e308)); such a tick is dropped whole and counted.
        # Each coefficient stays within the amplitude bound, so a sum of them cannot
        # overflow either.
        bound = self.max_rad / a
        v_lo, v_hi = self._coeffs(lo), self._coeffs(hi)
        f0 = 1.0 - f
        new_lo, new_hi = list(v_lo), list(v_hi)
        for i in range(len(gain)):
            d = gain[i] * acc[i]
            new_lo[i] = _bounded(v_lo[i] + d * f0, bound)
            new_hi[i] = _bounded(v_hi[i] + d * f, bound)
        if dc is None or not math.isfinite(dc) or not all(
                cmath.isfinite(c) for c in new_lo + new_hi):
            self.dropped += 1
            return
        self._dc = dc
        v_lo[:] = new_lo
        v_hi[:] = new_hi


def _bounded(c: complex, bound: float) -> complex:
    m = abs(c)
    return c * (bound / m) if m > bound else c


class FeedbackCorrection:
    """
    Feed-forward (tuned, or kinematic without a table) plus a learned per-phase feed-forward.

    The learned part (PhaseLearner) adapts from the head IMU's yaw rate (gyro only: no
    orientation is needed, and a constant bias does not matter) with the IMU's delay
    compensated in phase, so it holds up at 50 Hz commands, 50-200 Hz IMU and tens of
    milliseconds of delay.
    """

    def __init__(self, params: 'GaitParams') -> None:
        self.base = TunedCorrection(params)
        self.note = self.base.note
        # The feed-forward's factors come straight from the base (no wrapper per tick).
        self.gains = self.base.gains
        self.turn_gains = self.base.turn_gains
        self.third_gains = self.base.third_gains
        self.learner = PhaseLearner(params.feedback_harmonics, params.feedback_learning_rate,
                                    params.feedback_lag_s,
                                    min(params.feedback_max_rad, params.joint_limit_rad))
        self._rate = 0.0

    def set_actuation(self, frame_period_s: float) -> None:
        """Learn no harmonic at or above half the command path's frame rate (period s)."""
        self.learner.max_harmonic_hz = 0.5 / frame_period_s if frame_period_s > 0.0 \
            else math.inf
        self.learner.reset_gains()

    def adopt(self, other: object) -> None:
        """Keep what the previous feedback correction learned."""
        learner = getattr(other, 'learner', None)
        if learner is not None:
            self.learner.adopt(learner)

    def trim(self, state: GaitState, sensors: Samples) -> float:
        u, self._rate = self.learner.step(state, sensors)
        return u

    def trim_rate(self, state: GaitState) -> float:
        """Return the rate of the last trim, rad/s (for the joint-1 velocity target)."""
        return self._rate
