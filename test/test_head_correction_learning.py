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
The learned feedback correction, the gyro bias, the heading hold and the fallbacks (core).

The synthetic plant: the head's yaw rate is the rate of (joint-1 correction, delayed by a
servo lag) minus the rate of the correction the robot really needs (the kinematic one
plus harmonics the gait cannot know); the gait sees it through a 100 Hz gyro with delay,
noise and bias, at 50 Hz ticks.
"""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from snake_gait import serpenoid
from snake_gait.corrections import HeadSensors
from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams
from snake_sim.evaluation.metrics import lowpass

OMEGA = 1.25 * math.pi
TICK = 0.02


def needed_rate(t, a):
    """Rate of the joint-1 correction the synthetic robot needs beyond the gait's (rad/s)."""
    u = OMEGA * t
    return a * OMEGA * (0.12 * math.cos(u + 0.7) + 3 * 0.05 * math.cos(3 * u - 0.4)
                        + 5 * 0.02 * math.cos(5 * u + 1.1))


def run_plant(params, duration_s, delay_s=0.03, bias=0.02, noise=0.01, lag_s=0.03,
              imu_hz=100.0, orientation=False, seed=3, gen=None, start_at_rest=False,
              on_tick=None):
    """Return (times, head yaw rates at the IMU samples, generator, events)."""
    rng = np.random.default_rng(seed)
    gen = gen or GaitGenerator(params, start_at_rest=start_at_rest)
    # What the robot needs: the kinematic correction (in step with the gait) plus harmonics.
    need = GaitGenerator(params.replace(head_correction='kinematic'),
                         start_at_rest=start_at_rest)
    need._phase = gen._phase
    a = params.winding_angle
    ticks_t, ticks_c, ticks_k = [], [], []
    t_samples, rates, pending, events = [], [], [], []
    j = 0                     # samples and ticks counted in integers: no drift between them
    tick = 0
    t = 0.0
    yaw = 0.0
    while t < duration_s:
        t_next = (tick + 1) * TICK
        while j / imu_hz < t_next - 1e-9:
            ts = j / imu_hz
            # The plant: the correction applied lag_s ago, minus what the robot needs.
            r = (rate_at(ticks_t, ticks_c, ts - lag_s) - rate_at(ticks_t, ticks_k, ts)
                 - needed_rate(ts, a) * (params.omega != 0.0))
            yaw += r / imu_hz
            t_samples.append(ts)
            rates.append(r)
            pending.append((ts, r + bias + noise * rng.standard_normal(), yaw))
            j += 1
        tick += 1
        t = t_next
        ready = [s for s in pending if s[0] + delay_s <= t]
        pending = [s for s in pending if s[0] + delay_s > t]
        sensors = tuple(HeadSensors(y if orientation else None, m, t - ts) for ts, m, y in ready)
        if on_tick is not None:
            on_tick(t, gen)
        out = gen.step(TICK, sensors or None)
        events.extend(out.events)
        ticks_t.append(t)
        ticks_c.append(correction_rate(out))
        ticks_k.append(correction_rate(need.step(TICK)))
    return np.asarray(t_samples), np.asarray(rates), gen, events


def correction_rate(out):
    """Return the rate of joint 1's head correction, rad/s: its velocity less the wave's."""
    return out.velocities[0] + out.alpha * out.omega * math.cos(-out.phase)


def rate_at(ts, rates, t):
    """Return the rate the servo follows: the commanded ones, linear between ticks."""
    if not ts or t < ts[0]:
        return 0.0
    return float(np.interp(t, ts, rates))


def robot7(**kw):
    # A 7-segment snake with kn 1.25 has no tuned table (the packaged ones are for kn 1): the
    # feedback mode learns on top of the kinematic correction.
    return GaitParams.from_winding(a=math.pi / 3, n_segments=7, kn=1.25, omega=OMEGA,
                                   head_correction='feedback', heading_hold=False, **kw)


def residual(t, r, start_s):
    """
    Return the RMS of the head yaw rate after start_s, low-passed at 10 Hz as metrics does.

    The servos follow each 50 Hz command's velocity until the next, so the rate has a
    50 Hz staircase no per-phase correction can remove; the filter leaves the gait's band.
    """
    return float(np.sqrt(np.mean(lowpass(r, 100.0)[t >= start_s] ** 2)))


def test_learning_cancels_the_periodic_swing_through_delay_noise_and_bias():
    t, r_off, _, _ = run_plant(robot7(feedback_learning_rate=0.0), 30.0)
    t, r_on, gen, _ = run_plant(robot7(), 30.0)
    off, on = residual(t, r_off, 20.0), residual(t, r_on, 20.0)
    assert off > 0.3                      # the unlearned swing: about 0.4 rad/s RMS
    assert off / on >= 30.0


@pytest.mark.parametrize('delay_s, lag_s', [(0.05, 0.03), (0.0, 0.0), (0.05, 0.06)])
def test_learning_stays_stable_with_delay_and_a_wrong_lag_model(delay_s, lag_s):
    # feedback_lag_s is 0.03 s: a plant lag of 60 ms is a model phase error of 47 deg at
    # the seventh harmonic, 74 deg at the eleventh. It also lags the kinematic feed-forward,
    # which the learning must then make up for: more than the default bound allows.
    t, r, gen, _ = run_plant(robot7(feedback_max_rad=0.6), 60.0, delay_s=delay_s,
                             lag_s=lag_s)
    assert residual(t, r, 50.0) < 0.02
    assert residual(t, r, 50.0) <= residual(t, r, 30.0) * 1.2 + 1e-3     # not growing


def test_a_harmonic_above_half_the_frame_rate_is_neither_learned_nor_applied():
    # A command path of 4 frames/s (2 Hz at most) at the gait's 0.625 Hz: harmonics 1 to 3
    # are learned, the robot's fifth (needed_rate) is not, and none of it reaches joint 1.
    gen = GaitGenerator(robot7())
    gen.set_actuation(0.25)
    learner = gen._mix[-1][0].corr.learner
    assert learner.harmonics_at(OMEGA) == 3
    t, r, gen, _ = run_plant(robot7(), 20.0, gen=gen)
    coeffs = [c for key, v in learner.bins.items() for c in v[3:]]
    assert coeffs and all(c == 0j for c in coeffs)
    assert any(abs(v[2]) > 0.01 for v in learner.bins.values())   # the third is learned
    # What the plant is left with at the fifth harmonic is what it needs there.
    sel = t >= 12.0
    w5 = np.exp(-5j * OMEGA * t[sel])
    fifth = abs(2.0 * np.mean(r[sel] * w5))
    need5 = 5 * 0.02 * OMEGA * robot7().winding_angle
    assert fifth == pytest.approx(need5, rel=0.2)
    # On a path that carries it, the same learner cancels it.
    gen.set_actuation(0.02)
    assert learner.harmonics_at(OMEGA) == len(learner.k)


def test_a_constant_gyro_bias_changes_nothing_learned():
    results = {}
    for bias in (0.0, 0.3):
        t, r, gen, _ = run_plant(robot7(), 30.0, bias=bias, noise=0.0)
        results[bias] = (residual(t, r, 20.0), gen._mix[-1][0].corr.learner.bins)
    assert results[0.3][0] == pytest.approx(results[0.0][0], rel=0.05, abs=1e-3)
    for key, coeffs in results[0.0][1].items():
        biased = results[0.3][1][key]
        assert np.allclose(coeffs, biased, atol=2e-3)


def test_learned_amplitude_is_bounded():
    p = robot7(feedback_max_rad=0.05)
    t, r, gen, _ = run_plant(p, 20.0, bias=0.0)
    kin = GaitGenerator(p.replace(head_correction='kinematic'), start_at_rest=False)
    kin._phase = gen._phase
    learned = [gen.step(TICK).correction - kin.step(TICK).correction for _ in range(200)]
    # The bound is on the sum of the harmonics' amplitudes, so the peak stays below it.
    assert 0.02 < max(np.abs(learned)) <= 0.05 + 1e-9


def test_learning_scales_with_alpha_and_never_jumps():
    p = robot7()
    gen = GaitGenerator(p, start_at_rest=False)
    run_plant(p, 20.0, gen=gen)
    prev = gen.step(TICK).positions
    gen.command(alpha=p.alpha / 2)
    for _ in range(300):
        out = gen.step(TICK)
        assert np.max(np.abs(out.positions - prev)) <= p.servo_max_speed_rad_s * TICK + 1e-12
        prev = out.positions
    # The learned part is per unit winding angle: it halves with alpha, nothing is lost.
    learner = gen._mix[-1][0].corr.learner
    assert any(abs(c) > 1e-3 for v in learner.bins.values() for c in v)


def test_changing_a_feedback_setting_keeps_what_was_learned():
    p = robot7()

    def change(t, gen):
        if abs(t - 25.0) < 1e-9:
            gen.set_params(p.replace(feedback_max_rad=0.4, feedback_harmonics=9))
            new = gen._mix[-1][0].corr.learner
            assert any(abs(c) > 0.01 for v in new.bins.values() for c in v)

    t, r, gen, _ = run_plant(p, 30.0, on_tick=change)
    assert residual(t, r, 25.0) < 2.0 * residual(t[t < 25.0], r[t < 25.0], 22.0) + 0.005


def standing_still(gen, seconds, bias, noise=0.01, seed=5, yaw=False):
    rng = np.random.default_rng(seed)
    events = []
    for _ in range(int(seconds / TICK)):
        samples = tuple(HeadSensors(0.0 if yaw else None, bias + noise * rng.standard_normal(),
                                    age) for age in (0.035, 0.025))
        events.extend(gen.step(TICK, samples).events)
    return events


def test_gyro_bias_is_estimated_standing_still_and_reported_once():
    gen = GaitGenerator(GaitParams(head_correction='feedback', omega=0.0, alpha=0.0))
    events = standing_still(gen, 5.0, bias=0.02)
    reports = [text for level, text in events if 'gyro bias' in text]
    assert len(reports) == 1 and '+0.01' in reports[0] or '+0.02' in reports[0]
    assert gen.gyro_bias == pytest.approx(0.02, abs=0.002)
    # Moving, no estimate; standing still again, a new one.
    gen.command(omega=OMEGA, alpha=0.5)
    moving = standing_still(gen, 5.0, bias=0.03, noise=0.0)
    assert not [t for _, t in moving if 'gyro bias' in t]
    gen.command(omega=0.0)
    events = standing_still(gen, 6.0, bias=0.03, noise=0.0)
    assert len([t for _, t in events if 'gyro bias' in t]) == 1
    assert gen.gyro_bias == pytest.approx(0.03, abs=1e-6)


def test_a_robot_carried_around_gives_no_bias_estimate():
    gen = GaitGenerator(GaitParams(head_correction='feedback', omega=0.0))
    rng = np.random.default_rng(1)
    for i in range(300):
        gen.step(TICK, HeadSensors(None, 0.5 * math.sin(i * 0.1) + 0.01 * rng.standard_normal()))
    assert gen.gyro_bias is None


def test_start_waits_for_the_bias_of_a_gyro_only_imu_but_not_for_orientation():
    p = GaitParams.from_winding(a=math.pi / 3, omega=OMEGA, head_correction='feedback')
    gyro_only = GaitGenerator(p)
    standing_still(gyro_only, 1.0, bias=0.02)
    assert gyro_only.step(TICK).omega == 0.0             # still calibrating
    standing_still(gyro_only, 0.5, bias=0.02)
    assert gyro_only.gyro_bias is not None
    assert gyro_only.step(TICK).omega > 0.0              # ramping in
    with_yaw = GaitGenerator(p)
    standing_still(with_yaw, 0.1, bias=0.02, yaw=True)
    assert with_yaw.step(TICK).omega > 0.0
    tuned_no_hold = GaitGenerator(p.replace(head_correction='tuned', heading_hold=False))
    assert tuned_no_hold.step(TICK).omega > 0.0          # does not use the IMU: no wait
    no_imu = GaitGenerator(p)
    omegas = [no_imu.step(TICK).omega for _ in range(20)]
    assert omegas[-1] > 0.0 and omegas.count(0.0) <= 14   # no IMU at all: a short grace only


def test_heading_hold_keeps_course_from_the_integrated_gyro():
    """A steady turn the gait does not command (a miscalibrated robot): the hold stops it."""
    p = GaitParams.from_winding(a=math.pi / 3, omega=OMEGA, head_correction='tuned')
    gen = GaitGenerator(p)
    standing_still(gen, 2.0, bias=0.02)
    assert gen.gyro_bias is not None
    rng = np.random.default_rng(2)
    heading_rate = 0.0
    for _ in range(int(40.0 / TICK)):
        # The robot turns at 0.05 rad/s by itself, and answers gamma at 4 rad/s per rad.
        heading_rate = 0.05 + 4.0 * gen.heading_trim
        s = tuple(HeadSensors(None, heading_rate + 0.02 + 0.01 * rng.standard_normal(), age)
                  for age in (0.035, 0.025))
        gen.step(TICK, s)
    assert abs(heading_rate) < 0.005
    assert gen.heading_trim == pytest.approx(-0.0125, rel=0.1)


def test_heading_hold_pauses_and_warns_once_without_a_trustworthy_heading():
    p = GaitParams.from_winding(a=math.pi / 3, omega=OMEGA, head_correction='tuned')
    gen = GaitGenerator(p, start_at_rest=False)       # moving at once: no bias estimate
    events = []
    for _ in range(int(20.0 / TICK)):
        events.extend(gen.step(TICK, HeadSensors(None, 0.3)).events)
        assert gen.heading_trim == 0.0
    paused = [(lv, t) for lv, t in events if 'heading hold paused' in t]
    assert len(paused) == 1 and paused[0][0] == 'warning' and 'bias' in paused[0][1]
    # With orientation the hold works; then the IMU goes silent: paused, warned once.
    gen = GaitGenerator(p, start_at_rest=False)
    events = []
    for i in range(int(20.0 / TICK)):
        events.extend(gen.step(TICK, HeadSensors(0.01 * i * TICK, 0.01)).events)
    trim = gen.heading_trim
    assert trim < -0.005                              # it was steering against the turn
    for _ in range(200):
        events.extend(gen.step(TICK).events)
    stale = [t for _, t in events if 'no head IMU sample' in t]
    assert len(stale) == 1
    assert gen.heading_trim == pytest.approx(gen._hold.integral)


@pytest.mark.parametrize('bad', [HeadSensors(None, math.nan), HeadSensors(math.inf, 0.1),
                                 HeadSensors(0.1, 0.1, math.nan)])
def test_a_bad_sample_never_reaches_an_integrator(bad):
    p = GaitParams.from_winding(a=math.pi / 3, omega=OMEGA, head_correction='feedback')
    gen = GaitGenerator(p, start_at_rest=False)
    events = []
    for i in range(int(10.0 / TICK)):
        events.extend(gen.step(TICK, (HeadSensors(0.0, 0.0, 0.01), bad)).events)
        assert math.isfinite(gen.heading_trim)
    learner = gen._mix[-1][0].corr.learner
    assert all(np.all(np.isfinite(v)) for v in learner.bins.values())
    assert any('ignored' in t for _, t in events)
    assert gen.heading_trim == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('n, kn', [(5, 1.0), (8, 1.0), (10, 1.0), (7, 1.5), (9, 1.5)])
@pytest.mark.parametrize('mode', ['tuned', 'feedback'])
def test_every_mode_starts_for_any_robot_and_says_what_it_falls_back_to(n, kn, mode):
    p = GaitParams.from_winding(a=math.pi / 4, n_segments=n, kn=kn, omega=OMEGA,
                                head_correction=mode)
    gen = GaitGenerator(p)
    notes = [t for _, t in gen.step(TICK).events if 'kinematic' in t]
    assert len(notes) == 1
    assert 'snake-tune' in notes[0] and f'n_segments {n}' in notes[0]
    assert not any('kinematic' in t for _ in range(50) for _, t in gen.step(TICK).events)
    out = GaitGenerator(p, start_at_rest=False).step(TICK)
    assert out.correction_g == pytest.approx(1.0)
    assert out.correction_h == pytest.approx(serpenoid.kinematic_h(p.beta_rad))


def test_the_thesis_robot_has_its_table_and_no_note():
    p = GaitParams.from_winding(a=math.pi / 3, omega=OMEGA, head_correction='tuned')
    assert not GaitGenerator(p).step(TICK).events


def test_lowering_the_joint_limit_ramps_at_the_servo_speed():
    p = GaitParams(alpha=1.2, omega=OMEGA, joint_limit_rad=1.5)
    gen = GaitGenerator(p, start_at_rest=False)
    for _ in range(40):
        prev = gen.step(TICK).positions
    assert np.max(np.abs(prev)) > 1.0
    p = p.replace(joint_limit_rad=0.3, alpha=0.2, feedback_max_rad=0.2)
    gen.set_params(p)
    for i in range(200):
        out = gen.step(TICK)
        assert np.max(np.abs(out.positions - prev)) <= p.servo_max_speed_rad_s * TICK + 1e-12
        prev = out.positions
    assert np.max(np.abs(prev)) <= 0.3 + 1e-12


CHANGES = st.one_of(
    st.tuples(st.just('joint_limit_rad'), st.floats(0.05, 3.0)),
    st.tuples(st.just('servo_max_speed_rad_s'), st.floats(0.2, 10.0)),
    st.tuples(st.just('alpha'), st.floats(0.0, 1.5)),
    st.tuples(st.just('gamma'), st.floats(-0.5, 0.5)),
    st.tuples(st.just('head_correction'), st.sampled_from(['off', 'kinematic', 'tuned',
                                                           'feedback', 'fixed'])),
    st.tuples(st.just('feedback_max_rad'), st.floats(0.0, 0.5)),
    st.tuples(st.just('feedback_harmonics'), st.integers(1, 12)),
    st.tuples(st.just('transition_s'), st.floats(0.0, 2.0)),
    st.tuples(st.just('correction_gain'), st.floats(0.0, 5.0)),
    st.tuples(st.just('gait'), st.sampled_from(['serpentine', 'caterpillar'])),
)


@settings(max_examples=60, deadline=None)
@given(changes=st.lists(st.tuples(CHANGES, st.integers(1, 40)), min_size=1, max_size=12),
       rate=st.floats(-0.5, 0.5))
def test_no_parameter_change_steps_a_target_beyond_the_servo_speed(changes, rate):
    p = GaitParams(alpha=1.0, omega=OMEGA, joint_limit_rad=1.5, head_correction='feedback')
    gen = GaitGenerator(p, start_at_rest=False)
    prev = gen.step(TICK).positions
    for i, ((name, value), ticks) in enumerate(changes):
        try:
            p = p.replace(**{name: value})
        except ValueError:
            continue
        gen.set_params(p)
        for k in range(ticks):
            out = gen.step(TICK, HeadSensors(None, rate * math.sin(0.3 * k), 0.03))
            assert np.all(np.isfinite(out.positions)) and np.all(np.isfinite(out.velocities))
            step = np.abs(out.positions - prev)
            assert np.max(step) <= p.servo_max_speed_rad_s * TICK + 1e-9
            # Outside a lowered limit a target only moves towards it.
            outside = np.abs(out.positions) > p.joint_limit_rad + 1e-12
            assert np.all(np.abs(out.positions[outside]) <= np.abs(prev[outside]) + 1e-12)
            prev = out.positions


def test_heading_hold_trims_only_going_forward():
    """Backwards the heading answers gamma a body length late: the hold keeps its integral."""
    p = GaitParams.from_winding(a=math.pi / 3, omega=-OMEGA, head_correction='tuned')
    gen = GaitGenerator(p, start_at_rest=False)
    for i in range(int(20.0 / TICK)):
        gen.step(TICK, HeadSensors(-0.01 * i * TICK, -0.01))
        assert gen.heading_trim == 0.0
