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
The gait generator: serpenoid targets that stay continuous whatever the inputs do.

GaitGenerator holds the little state a gait needs (a phase accumulator, the live values of
omega, alpha and gamma as they ramp to their targets, and a blend between wave shapes), and
turns it into joint targets each tick: step(dt) -> GaitOutput. Time is always passed in;
nothing here reads a clock.

Continuity, in layers:
1. omega ramps with bounded acceleration, alpha and gamma with bounded rates, and a change
   of gamma travels from the leading joint down the body with the wave (follow the leader);
2. phase += omega * dt, so no change of omega makes the phase (or a target) jump, unlike the
   prototype's t = actionspeed * index;
3. a change of gait, head correction, (g, h) or wave shape blends the old and the new
   waveform over transition_s;
4. last, every target's step is limited to servo_max_speed_rad_s * dt and every target is
   clamped to +-joint_limit_rad. Layer 4 guarantees the bound whatever happens above it.
"""

import math
import typing

import numpy as np

from snake_common.joints import joint_names
from snake_common.validation import finite
from snake_gait import serpenoid
from snake_gait.adaptive import TravelDirection
from snake_gait.correction_modes import make_correction
from snake_gait.corrections import GaitState, HeadSensors, Samples
from snake_gait.gaits import gait_info, make_gait
from snake_gait.params import GaitParams, OMEGA_MAX_RAD_S

# Flags a GaitOutput may carry (the node turns them into throttled warnings).
CORRECTION_SCALED = 'correction_scaled'   # g lowered to keep joint 1 within its limit
GAMMA_CLAMPED = 'gamma_clamped'           # gamma lowered so that alpha + |gamma| fits
SLEW_LIMITED = 'slew_limited'             # a target was held to the servo speed
JOINT_CLAMPED = 'joint_clamped'           # a target was clamped to the joint limit
MAX_DT_S = 0.25                           # a longer gap (a paused clock) counts as this
HOLD_MODES = ('tuned', 'feedback')        # head-correction modes with heading hold
GYRO_SETTLE_S = 0.3                       # standing still this long before the gyro counts
STILL_JOINT_SPEED_RAD_S = 0.01            # every joint target slower than this: standing still
GYRO_STILL_MAX_RAD_S = 0.2                # a gyro rate above this standing still: being moved
GYRO_BIAS_TOLERANCE_RAD_S = 5e-4          # a bias window's halves must agree within this
GYRO_START_WAIT_WINDOWS = 4               # at start, wait at most this many windows for it
IMU_STALE_S = 0.25                        # no head IMU sample for this long: stale
# A yaw rate beyond this is no measurement: MEMS gyros end at +-2000..4000 deg/s (35-70
# rad/s; the BNO055 and MPU-6050 datasheets give +-2000 deg/s full scale).
MAX_YAW_RATE_RAD_S = 100.0
_NO_SAMPLES: tuple[HeadSensors, ...] = ()
Events = list[tuple[str, str]]     # (level 'info' or 'warning', text)
# (alpha rate rad/s, gamma rates rad/s per yaw joint)
Rates = tuple[float, np.ndarray]


class GaitOutput(typing.NamedTuple):
    """
    One tick of targets, all joints in joint_names() order, and the gait's live values.

    A NamedTuple (immutable, built every tick; cheaper than a frozen dataclass).
    """

    names: tuple[str, ...]
    positions: np.ndarray       # rad
    velocities: np.ndarray      # rad/s
    phase: float                # rad, in [0, 2 pi)
    omega: float                # rad/s
    alpha: float                # rad
    gamma: float                # rad
    correction: float           # rad, the head correction added to joint 1 (blended)
    correction_g: float         # the g in force (after any scaling)
    correction_h: float
    caterpillar_weight: float   # the caterpillar's weight in the blend (0 = another gait)
    flags: frozenset[str]
    # (level 'info' or 'warning', text): things to log once
    events: tuple[tuple[str, str], ...] = ()


def _shape_key(p: GaitParams) -> tuple[typing.Any, ...]:
    fields = gait_info(p.gait).fields
    return ((p.gait,) + tuple(getattr(p, f) for f in fields) +
            (p.head_correction, p.correction_gain, p.correction_phase, p.turn_k, p.turn_h,
             p.third_k, p.third_h,
             p.correction_table,
             p.feedback_learning_rate, p.feedback_harmonics, p.feedback_lag_s,
             min(p.feedback_max_rad, p.joint_limit_rad)))


class _Shape:
    """A waveform: gait, wave shape and correction mode (not the live omega/alpha/gamma)."""

    def __init__(self, params: GaitParams) -> None:
        self.key = _shape_key(params)
        info = gait_info(params.gait)
        self.caterpillar = params.gait == 'caterpillar'
        self.corrected = info.head_correction
        self.beta = params.beta_rad
        # The plain waveform depends on these only: shapes that share it (a change of head
        # correction) are blended by their joint-1 terms alone.
        self.base_key = self.key[:1 + len(info.fields)]
        self.base = make_gait(params).waveform
        self.corr = make_correction(params)
        self.turn_gains = getattr(self.corr, 'turn_gains', None)
        self.third_gains = getattr(self.corr, 'third_gains', None)
        self.trim_rate = getattr(self.corr, 'trim_rate', None)
        self.note = getattr(self.corr, 'note', None)
        self._g_max_key: tuple[float, float, float, float] | None = None
        self._g_max = math.inf

    def head(self, phase: float, omega: float, alpha: float, gamma1: float, rates: Rates,
             limit: float, dt: float, sensors: Samples,
             flags: set[str]) -> tuple[float, float, float, float]:
        """Return (eta, eta_rate, g, h): the head correction on joint 1 (rad, rad/s)."""
        if not self.corrected:
            return 0.0, 0.0, 0.0, 0.0
        a = serpenoid.winding_from_alpha(alpha, self.beta)
        state = GaitState(phase, omega, alpha, gamma1, self.beta, a, dt)
        g, h = self.corr.gains(state)
        if g > 0.0:
            key = (alpha, gamma1, h, limit)
            if key != self._g_max_key:      # steady most of the time: solve once per change
                self._g_max_key = key
                self._g_max = serpenoid.max_correction_gain(alpha, gamma1, a, h, self.beta,
                                                            limit)
            g_max = self._g_max
            if g > g_max:
                g = g_max
                flags.add(CORRECTION_SCALED)
        a_rate = serpenoid.winding_from_alpha(rates[0], self.beta) if rates[0] else 0.0
        eta, eta_rate = serpenoid.correction(phase, omega, g, a, h, self.beta, a_rate)
        for order, gains, scale in ((2, self.turn_gains, gamma1), (3, self.third_gains, a)):
            if gains is None or scale == 0.0:
                continue
            k, hk = gains(state)
            if k:
                term, term_rate = serpenoid.harmonic_term(order, phase, omega, k, scale, hk,
                                                          self.beta)
                eta += term
                eta_rate += term_rate
        eta += self.corr.trim(state, sensors)
        if self.trim_rate is not None:
            eta_rate += self.trim_rate(state)
        return eta, eta_rate, g, h


class _GyroBias:
    """
    The gyro's bias, from its mean while the snake stands still (at start, whenever omega is 0).

    Samples count after GYRO_SETTLE_S of commanded stillness. The body may still be settling
    then (a curled snake on wheels creeps for a second), so a window of gyro_bias_window_s
    is accepted only when the means of its two halves agree within their noise (3 sigma of
    the difference, plus GYRO_BIAS_TOLERANCE_RAD_S); otherwise its older half is dropped and
    the window slides on. The estimate is reported once per still period (an event) and
    refined while the snake keeps still. A rate above GYRO_STILL_MAX_RAD_S (the robot is
    being carried) restarts the window.
    """

    def __init__(self) -> None:
        self.value: float | None = None
        self._restart()

    def _restart(self) -> None:
        self._rates: list[float] = []
        self._span = 0.0
        self._accepted = False
        self._sum = 0.0
        self._count = 0

    def update(self, still_s: float, samples: Samples, dt: float, window_s: float,
               events: Events) -> None:
        if still_s < GYRO_SETTLE_S:
            if self._rates or self._count:
                self._restart()
            return
        for s in samples:
            if abs(s.yaw_rate_rad_s) > GYRO_STILL_MAX_RAD_S:
                self._restart()
                return
        if self._accepted:
            for s in samples:       # refine while still
                self._sum += s.yaw_rate_rad_s
                self._count += 1
            self.value = self._sum / self._count
            return
        self._rates.extend(s.yaw_rate_rad_s for s in samples)
        if self._rates:
            self._span += dt
        if self._span < window_s or len(self._rates) < 10:
            return
        rates = self._rates
        half = len(rates) // 2
        older, newer = rates[:half], rates[half:]
        m_old = sum(older) / len(older)
        m_new = sum(newer) / len(newer)
        mean = sum(rates) / len(rates)
        var = sum((r - mean) ** 2 for r in rates) / (len(rates) - 1)
        sigma_diff = math.sqrt(var * (1.0 / len(older) + 1.0 / len(newer)))
        if abs(m_new - m_old) > 3.0 * sigma_diff + GYRO_BIAS_TOLERANCE_RAD_S:
            del rates[:half]        # still settling: slide the window on
            self._span *= len(rates) / (len(rates) + half)
            return
        self._accepted = True
        self._sum, self._count = sum(rates), len(rates)
        self.value = mean
        events.append(('info', f'gyro bias estimated standing still: {mean:+.5f} rad/s '
                               f'({math.degrees(mean):+.3f} deg/s, {len(rates)} samples over '
                               f'{self._span:.1f} s)'))
        self._rates = []


class _HeadingHold:
    """
    A PI trim of gamma that keeps the direction of travel (head IMU).

    The heading comes from the IMU's orientation when it has one, else from the gyro rate
    integrated with the standing-still bias removed. It answers gamma like an integrator
    (about v / link length rad/s per rad) behind a delay of about a gait cycle (gamma enters
    at the head and travels down the body with the wave, and the travel direction is known
    only as a one-cycle average), so the loop is kept slow: a P term that closes it over
    several cycles and a small I term for a steady bias (a miscalibrated servo, an
    asymmetric floor). When the heading cannot be trusted (no orientation and no bias
    estimate, or the IMU stale) it stops trimming, keeps its integral and warns once.
    """

    def __init__(self) -> None:
        self.direction = TravelDirection()
        self.trim = 0.0
        self.integral = 0.0
        self._ref: float | None = None
        self._phase_total = 0.0
        self._gyro_heading = 0.0
        self._last_sample_t: float | None = None
        self._since_sample = math.inf
        self._distrust: str | None = None     # why the heading is not trustworthy (warned once)
        self._last_heading: float | None = None
        self._seen_samples = False

    def _release(self) -> float:
        # Commanded turns, stops and an untrustworthy heading release the hold; the I term
        # stays (it is what the robot needs to go straight) and the reference is taken anew.
        self._ref = None
        self.direction.reset()
        self.trim = self.integral
        return self.trim

    def _heading(self, samples: Samples, bias: float | None,
                 time_s: float) -> tuple[float | None, str | None]:
        """Return the latest heading (rad, unwrapped) and why it is not trustworthy."""
        heading: float | None = None
        why: str | None = None
        for s in samples:
            t = time_s - s.age_s
            if s.yaw_rad is not None:
                heading = s.yaw_rad
                self._last_sample_t = t
                continue
            if bias is None:
                why = 'the head IMU gives no orientation and the gyro bias is not known yet ' \
                      '(it is estimated while the snake stands still)'
                continue
            if self._last_sample_t is not None and 0.0 < t - self._last_sample_t < IMU_STALE_S:
                self._gyro_heading += (s.yaw_rate_rad_s - bias) * (t - self._last_sample_t)
            self._last_sample_t = t
            heading = self._gyro_heading
        return heading, why

    def update(self, on: bool, dphase: float, samples: Samples, bias: float | None,
               time_s: float, dt: float, params: GaitParams, events: Events) -> float:
        if samples:
            self._since_sample = 0.0
            self._seen_samples = True
        else:
            self._since_sample += dt
        if not on:
            return self._release()
        why: str | None = None
        heading: float | None
        if self._since_sample > IMU_STALE_S:
            why = f'no head IMU sample for over {IMU_STALE_S:g} s' if self._seen_samples else \
                'no head IMU data'
            heading = None
        else:
            heading, why = self._heading(samples, bias, time_s)
            if heading is None and why is None:
                heading = self._last_heading    # no sample this tick: the IMU is slower
        if why is not None:
            if self._distrust != why:
                self._distrust = why
                level = 'warning' if self._seen_samples or self._ref is not None else 'info'
                events.append((level, 'heading hold paused (gamma trim held at '
                               f'{self.integral:+.4f} rad): {why}'))
            self._last_sample_t = None
            self._last_heading = None
            return self._release()
        if self._distrust is not None:
            self._distrust = None
            events.append(('info', 'heading hold resumed: the heading signal is trustworthy '
                                   'again'))
        if heading is None:
            return self.trim
        self._last_heading = heading
        self._phase_total += abs(dphase)    # the estimator wants a growing phase
        self.direction.update(self._phase_total, heading)
        est = self.direction.estimate()
        if est is None:
            return self.trim
        if self._ref is None:
            self._ref = est
        err = est - self._ref
        lim = params.heading_hold_max_rad
        self.integral = min(lim, max(-lim, self.integral - params.heading_hold_ki * err * dt))
        self.trim = min(lim, max(-lim, self.integral - params.heading_hold_kp * err))
        return self.trim


class _GammaWave:
    """
    The steering bias enters at the leading joint and travels down the body with the wave.

    A joint gets the gamma the joint ahead of it had beta of phase earlier, so the body bends
    where the head turned (follow the leader) instead of curling all at once, which would
    swing the head, and its camera, by (n - 1) times the bias's rate. Standing still
    (omega = 0) a change reaches only the leading joint; the rest follows when the wave runs.
    """

    def __init__(self, gamma0: float) -> None:
        self._before = gamma0       # the bias everywhere before the history starts
        self._ph: list[float] = []
        self._g: list[float] = []
        self._total = 0.0
        self._prev: np.ndarray | None = None
        # (gamma, n, values) once every joint has that gamma
        self._settled: tuple[float, int, np.ndarray] | None = None
        self._changed_at = 0.0      # the total phase at the last change of gamma

    def update(self, gamma: float, dphase: float, beta: float, n: int,
               dt: float) -> tuple[np.ndarray, np.ndarray]:
        self._total += abs(dphase)
        if not self._ph or gamma != self._g[-1]:
            self._changed_at = self._total
            self._settled = None
        if not self._ph or self._total > self._ph[-1]:
            self._ph.append(self._total)
            self._g.append(gamma)
        else:
            self._g[-1] = gamma     # no phase advance: only the leading joint sees it
        if self._settled is not None and self._settled[:2] == (gamma, n):
            values = self._settled[2]       # steady: skip the interpolation
        else:
            delays = np.arange(n) * beta
            if dphase < 0.0:
                delays = delays[::-1]       # moving backwards the tail leads
            values = np.interp(self._total - delays, self._ph, self._g, left=self._before)
            if self._total - self._changed_at > n * beta and self._before == gamma:
                self._settled = (gamma, n, values)
        if self._prev is None or dt <= 0.0:
            rates = np.zeros(n)
        else:
            rates = (values - self._prev) / dt
        self._prev = values
        horizon = self._total - n * beta - 1.0
        if len(self._ph) > 64 and self._ph[32] < horizon:
            self._before = self._g[31]
            del self._ph[:32]
            del self._g[:32]
        return values, rates


def _smoothstep(w: float) -> float:
    return w * w * (3.0 - 2.0 * w)


def _approach(value: float, target: float, max_step: float) -> float:
    if value < target:
        return min(target, value + max_step)
    return max(target, value - max_step)


class GaitGenerator:
    """Targets of every joint for any registered gait (snake_gait.gaits), continuous in time."""

    def __init__(self, params: GaitParams | None = None, start_at_rest: bool = True) -> None:
        """Start with params (GaitParams); at rest (alpha and omega ramp in) by default."""
        params = params if params is not None else GaitParams()
        self._params = params
        self.names = tuple(joint_names(params.n_segments))
        self._n = params.n_joints
        self._phase = 0.0
        self._target = {'omega': params.omega, 'alpha': params.alpha, 'gamma': params.gamma}
        if start_at_rest:
            self._live = {'omega': 0.0, 'alpha': 0.0, 'gamma': 0.0}
        else:
            self._live = dict(self._target)
        self._events: Events = []
        # What the command path reported (set_actuation): its frame period, s.
        self._actuation: float | None = None
        # [shape, weight] pairs, oldest first: the waveforms being blended
        self._mix: list[list[typing.Any]] = [[self._new_shape(params), 1.0]]
        self._last_pos: np.ndarray | None = None
        self._last_speed = 0.0
        self._time_s = 0.0
        self._still_s = 0.0
        self._calibrating = start_at_rest
        self._gyro_only_seen = False
        self._bias = _GyroBias()
        self._hold = _HeadingHold()
        self._gamma_wave = _GammaWave(self._live['gamma'])

    @property
    def params(self) -> GaitParams:
        """Return the GaitParams in force."""
        return self._params

    @property
    def targets(self) -> dict[str, float]:
        """Return the targets the live omega, alpha and gamma are ramping to (a copy)."""
        return dict(self._target)

    def set_params(self, params: GaitParams) -> None:
        """
        Change the parameters live; omega/alpha/gamma targets follow the ones that changed.

        Raises ValueError if n_segments changes (that needs a new generator) or the
        correction mode cannot be built (a missing table); then nothing changes.
        """
        if params.n_segments != self._params.n_segments:
            raise ValueError(f'n_segments = {params.n_segments!r} cannot change while running '
                             f'(it is {self._params.n_segments}): restart the gait')
        shape = None
        if _shape_key(params) != self._mix[-1][0].key:
            shape = self._new_shape(params, self._mix[-1][0])
        old = self._params
        self._params = params
        for name in ('omega', 'alpha', 'gamma'):
            if getattr(params, name) != getattr(old, name):
                self._target[name] = getattr(params, name)
        if shape is not None:
            self._mix.append([shape, 0.0])
            if params.transition_s <= 0.0:
                self._mix = [[self._mix[-1][0], 1.0]]

    def command(self, omega: float | None = None, alpha: float | None = None,
                gamma: float | None = None) -> None:
        """
        Set new targets for any of omega (rad/s), alpha (rad) and gamma (rad).

        Values are clamped to what the parameters allow (|omega| <= 6 pi rad/s, alpha within
        [0, joint_limit_rad]; gamma is fitted at each tick so that alpha + |gamma| stays within
        the joint limit). Raises ValueError, naming the input, for NaN, inf or a non-number;
        then nothing changes.
        """
        values = {k: v for k, v in (('omega', omega), ('alpha', alpha), ('gamma', gamma))
                  if v is not None}
        checked = {k: finite(k, v) for k, v in values.items()}
        lim = self._params.joint_limit_rad
        if 'omega' in checked:
            checked['omega'] = min(max(checked['omega'], -OMEGA_MAX_RAD_S), OMEGA_MAX_RAD_S)
        if 'alpha' in checked:
            checked['alpha'] = min(max(checked['alpha'], 0.0), lim)
        if 'gamma' in checked:
            checked['gamma'] = min(max(checked['gamma'], -lim), lim)
        self._target.update(checked)

    def resume_from(self, positions: typing.Sequence[float] | np.ndarray) -> None:
        """
        Make positions (rad, every joint in gait order) the last targets, as if sent.

        For a gait whose targets were not followed for a while (another controller moved the
        joints): the next steps start there and reach the gait's pose at the servo's speed,
        never in one jump. Raises ValueError for a wrong length or a non-finite value.
        """
        pos = np.array(positions, dtype=float)
        if pos.shape != (len(self.names),):
            raise ValueError(f'resume_from: {pos.size} positions for {len(self.names)} joints')
        if not np.all(np.isfinite(pos)):
            raise ValueError('resume_from: the positions are not all finite')
        self._last_pos = pos

    def step(self, dt: float,
             sensors: HeadSensors | typing.Sequence[HeadSensors] | None = None) -> GaitOutput:
        """
        Advance the gait by dt seconds and return the GaitOutput for the new time.

        sensors: None, one snake_gait.corrections.HeadSensors, or a tuple/list of them (every
        head-IMU sample received since the previous tick, oldest first), for the feedback
        correction and the heading hold. A sample with a non-finite value is dropped (an
        event says so). Raises ValueError for a negative or non-finite dt.
        """
        if not (type(dt) is float and 0.0 <= dt <= MAX_DT_S):    # the per-tick fast path
            dt = finite('dt', dt)
            if dt < 0.0:
                raise ValueError(f'dt = {dt!r} is not allowed: it must be >= 0 s')
            dt = min(dt, MAX_DT_S)
        p = self._params
        lim = p.joint_limit_rad
        flags: set[str] = set()
        events = self._events
        self._events = []
        self._time_s += dt
        samples = self._samples(sensors, events)
        live, tgt = self._live, self._target

        if self._calibrating:
            self._calibrating = self._still_for_calibration(samples)
        alpha_prev = live['alpha']
        if not self._calibrating:
            live['omega'] = _approach(live['omega'], tgt['omega'], p.omega_accel_rad_s2 * dt)
            live['alpha'] = _approach(live['alpha'], tgt['alpha'], p.alpha_rate_rad_s * dt)
        gamma_room = max(0.0, lim - max(live['alpha'], tgt['alpha']))
        gamma_tgt = min(max(tgt['gamma'], -gamma_room), gamma_room)
        if gamma_tgt != tgt['gamma']:
            flags.add(GAMMA_CLAMPED)
        live['gamma'] = _approach(live['gamma'], gamma_tgt, p.gamma_rate_rad_s * dt)
        omega, alpha, gamma = live['omega'], live['alpha'], live['gamma']
        self._phase = (self._phase + omega * dt) % serpenoid.TWO_PI

        still = omega == 0.0 and self._last_speed < STILL_JOINT_SPEED_RAD_S
        self._still_s = self._still_s + dt if still else 0.0
        self._bias.update(self._still_s, samples, dt, p.gyro_bias_window_s, events)
        # Forward only: moving backwards the head trails, gamma enters at the tail and the
        # heading answers it about a body length later, where this loop would oscillate
        # (the hold then keeps its integral, which straightens either way).
        hold_on = (p.heading_hold and p.head_correction in HOLD_MODES
                   and self._mix[-1][0].corrected and tgt['gamma'] == 0.0 and omega > 0.05)
        gamma += self._hold.update(hold_on, omega * dt, samples, self._bias.value,
                                   self._time_s, dt, p, events)
        gammas, gamma_rates = self._gamma_wave.update(gamma, omega * dt, p.beta_rad, self._n, dt)
        rates = ((alpha - alpha_prev) / dt if dt > 0 else 0.0, gamma_rates)

        self._advance_mix(dt)
        pos, vel, eta, g, h, cat_w = self._blend(omega, alpha, gammas, rates, dt, samples,
                                                 flags)

        # No non-finite target leaves the generator, and none becomes the slew limit's
        # reference: such a joint holds where it is (its velocity 0), and says so.
        if not (np.isfinite(pos).all() and np.isfinite(vel).all()):
            bad = ~np.isfinite(pos)
            if bad.any():
                events.append(('warning', 'non-finite target of '
                               + ', '.join(n for n, b in zip(self.names, bad) if b)
                               + ': held where it was'))
            held = self._last_pos if self._last_pos is not None else np.zeros_like(pos)
            pos = np.where(bad, held, pos)
            vel = np.where(bad | ~np.isfinite(vel), 0.0, vel)
        # Clamp first, then limit the step: a lowered joint limit is reached at the servo's
        # speed, never in one tick.
        if np.abs(pos).max() > lim:
            out_of_range = np.abs(pos) > lim
            flags.add(JOINT_CLAMPED)
            pos = np.clip(pos, -lim, lim)
            vel = np.where(out_of_range, 0.0, vel)
        last = self._last_pos
        if last is not None:
            max_step = p.servo_max_speed_rad_s * dt
            delta = pos - last
            if np.abs(delta).max() > max_step:
                flags.add(SLEW_LIMITED)
                limited = np.abs(delta) > max_step
                pos = last + np.clip(delta, -max_step, max_step)
                slewed = (pos - last) / dt if dt > 0.0 else 0.0
                vel = np.where(limited, slewed, vel)
        # Standing still is judged by the targets' speed (only needed when omega is 0).
        self._last_speed = float(np.abs(vel).max()) if omega == 0.0 else math.inf
        self._last_pos = pos
        return GaitOutput(self.names, pos.copy(), vel, self._phase, omega, alpha, gamma, eta,
                          g, h, cat_w, frozenset(flags), tuple(events) if events else ())

    def _samples(self, sensors: HeadSensors | typing.Sequence[HeadSensors] | None,
                 events: Events) -> tuple[HeadSensors, ...]:
        if sensors is None:
            return _NO_SAMPLES
        if isinstance(sensors, HeadSensors):
            sensors = (sensors,)
        good = []
        for s in sensors:
            yaw, rate, age = s.yaw_rad, s.yaw_rate_rad_s, s.age_s
            if not (math.isfinite(rate) and (yaw is None or math.isfinite(yaw))
                    and math.isfinite(age)):
                events.append(('warning', f'head IMU sample ignored: not finite (yaw {yaw!r}, '
                                          f'yaw rate {rate!r}, age {age!r})'))
                continue
            if abs(rate) > MAX_YAW_RATE_RAD_S:
                events.append(('warning', f'head IMU sample ignored: yaw rate {rate!r} rad/s '
                                          f'is beyond any gyro (+-{MAX_YAW_RATE_RAD_S:g})'))
                continue
            if age < 0.0:
                s = HeadSensors(yaw, rate, 0.0)
            good.append(s)
        return tuple(good)

    def _still_for_calibration(self, samples: Samples) -> bool:
        # At start, in a mode that uses the head IMU, the snake stands still until the gyro
        # bias is known (a gyro-only IMU) or an orientation has been seen, at most
        # GYRO_SETTLE_S + GYRO_START_WAIT_WINDOWS * gyro_bias_window_s; without any IMU
        # sample in the first IMU_STALE_S it does not wait.
        p = self._params
        if not (p.head_correction == 'feedback' or
                (p.heading_hold and p.head_correction in HOLD_MODES)):
            return False
        if any(s.yaw_rad is not None for s in samples):
            return False
        if samples:
            self._gyro_only_seen = True
        elif not self._gyro_only_seen and self._time_s > IMU_STALE_S:
            return False        # no head IMU at all: nothing to wait for
        return (self._bias.value is None and
                self._time_s < GYRO_SETTLE_S + GYRO_START_WAIT_WINDOWS * p.gyro_bias_window_s)

    @property
    def gyro_bias(self) -> float | None:
        """Return the gyro bias estimated standing still, rad/s, or None."""
        return self._bias.value

    def set_actuation(self, frame_period_s: float) -> None:
        """
        Take the command path's frame period (s): what its frames can carry.

        The feedback correction learns no harmonic above half the frame rate
        (FeedbackCorrection.set_actuation); kept for every later shape.
        """
        self._actuation = float(frame_period_s)
        for shape, _w in self._mix:
            if hasattr(shape.corr, 'set_actuation'):
                shape.corr.set_actuation(self._actuation)

    def _new_shape(self, params: GaitParams, previous: _Shape | None = None) -> _Shape:
        shape = _Shape(params)
        if previous is not None and hasattr(shape.corr, 'adopt'):
            shape.corr.adopt(previous.corr)
        actuation = getattr(self, '_actuation', None)
        if actuation is not None and hasattr(shape.corr, 'set_actuation'):
            shape.corr.set_actuation(actuation)
        note = shape.note
        if note and (previous is None or previous.note != note):
            self._events.append(('info', note))
        return shape

    @property
    def heading_trim(self) -> float:
        """Return the heading hold's gamma trim in force, rad."""
        return self._hold.trim

    def _advance_mix(self, dt: float) -> None:
        if len(self._mix) == 1:
            return
        tr = self._params.transition_s
        newest = self._mix[-1]
        w_new = 1.0 if tr <= 0.0 else min(1.0, newest[1] + dt / tr)
        rest = sum(w for _, w in self._mix[:-1])
        scale = (1.0 - w_new) / rest if rest > 0.0 else 0.0
        for entry in self._mix[:-1]:
            entry[1] *= scale
        newest[1] = w_new
        self._mix = [e for e in self._mix if e[1] > 1e-9]

    def _blend(self, omega: float, alpha: float, gamma: np.ndarray, rates: Rates, dt: float,
               sensors: Samples,
               flags: set[str]) -> tuple[np.ndarray, np.ndarray, float, float, float, float]:
        lim, phase, mix = self._params.joint_limit_rad, self._phase, self._mix
        gamma1 = float(gamma[0])
        if len(mix) == 1:
            shape = mix[0][0]
            pos, vel = shape.base(phase, omega, alpha, gamma, rates)
            eta, eta_rate, g, h = shape.head(phase, omega, alpha, gamma1, rates, lim, dt,
                                             sensors, flags)
            pos[0] += eta
            vel[0] += eta_rate
            return pos, vel, eta, g, h, float(shape.caterpillar)
        weights = [_smoothstep(w) for _, w in mix]
        total = sum(weights)
        weights = [w / total for w in weights]
        eta = eta_rate = g = h = cat_w = 0.0
        same_base = all(shape.base_key == mix[0][0].base_key for shape, _ in mix)
        if same_base:
            pos, vel = mix[0][0].base(phase, omega, alpha, gamma, rates)
        else:
            pos = vel = 0.0
        for (shape, _), w in zip(mix, weights):
            e_i, r_i, g_i, h_i = shape.head(phase, omega, alpha, gamma1, rates, lim, dt,
                                            sensors, flags)
            if not same_base:
                p_i, v_i = shape.base(phase, omega, alpha, gamma, rates)
                p_i[0] += e_i
                v_i[0] += r_i
                pos = pos + w * p_i
                vel = vel + w * v_i
            eta += w * e_i
            eta_rate += w * r_i
            g += w * g_i
            h += w * h_i
            cat_w += w * float(shape.caterpillar)
        if same_base:
            pos[0] += eta
            vel[0] += eta_rate
        return pos, vel, eta, g, h, cat_w


def joint_targets(phase: float, params: GaitParams) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (positions, velocities) for all joints at phase (rad), params taken as they are.

    No ramps, blending or slew limit: the steady-state law, for plots, tests and tools.
    Positions are clamped to +-joint_limit_rad.
    """
    gen = GaitGenerator(params, start_at_rest=False)
    gen._phase = phase % serpenoid.TWO_PI
    out = gen.step(0.0)
    return out.positions, out.velocities


def ideal_head_angle(joint1_rad: float, phase: float, alpha: float, beta: float) -> float:
    """
    Return the head's absolute yaw (rad) on an ideal serpenoid body that follows its path.

    Kinematic oracle: the body behind joint 1 keeps the serpenoid shape and travels along it,
    so link k's absolute angle is theta_k = a cos(phase - (k - 3/2) beta) (against the mean
    direction of travel, gamma = 0); link 2's is a cos(phase - beta / 2). The head adds joint
    1's angle (front relative to rear): theta_1 = theta_2 + phi_1. Uncorrected, that is
    a cos(phase + beta / 2), which the kinematic correction cancels (docs/gait.md).
    """
    a = serpenoid.winding_from_alpha(alpha, beta)
    return a * math.cos(phase - beta / 2.0) + joint1_rad
