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

"""The gait core: the serpenoid law, the head correction, continuity and limits."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest

from snake_common.joints import joint_names
from snake_gait import serpenoid
from snake_gait.generator import CORRECTION_SCALED, GAMMA_CLAMPED
from snake_gait.generator import GaitGenerator, ideal_head_angle, joint_targets
from snake_gait.params import GaitParams

BETA9 = 2 * math.pi / 9
THESIS = {'a': math.pi / 3, 'kn': 1.0, 'n_segments': 9}


def test_thesis_alpha_is_41_04_degrees():
    p = GaitParams.from_winding(**THESIS)
    assert math.degrees(p.alpha) == pytest.approx(41.04, abs=0.005)
    assert p.beta_rad == pytest.approx(BETA9)
    assert p.winding_angle == pytest.approx(math.pi / 3)


def test_joint_names_order():
    assert joint_names(3) == ['joint_1_yaw', 'joint_2_yaw', 'joint_1_pitch', 'joint_2_pitch']
    with pytest.raises(ValueError, match='n_segments'):
        joint_names(1)


@pytest.mark.parametrize('phase', [0.0, math.pi / 2, 2.0])
def test_uncorrected_angles_match_hand_values(phase):
    alpha, gamma = 0.5, 0.1
    p = GaitParams(alpha=alpha, gamma=gamma, kn=1.0)
    pos, vel = joint_targets(phase, p)
    # phi_k = alpha sin((k - 1) beta - phase) + gamma for yaw joints; pitch joints straight.
    for k in range(1, 9):
        assert pos[k - 1] == pytest.approx(alpha * math.sin((k - 1) * BETA9 - phase) + gamma)
    assert_allclose(pos[8:], 0.0)
    # Two literal checks worked out by hand: phase 0, joint 1 = gamma; joint 3 =
    # 0.5 sin(4 pi / 9) + 0.1 = 0.5 * 0.98481 + 0.1.
    if phase == 0.0:
        assert pos[0] == pytest.approx(0.1)
        assert pos[2] == pytest.approx(0.592404, abs=1e-6)


def test_corrected_joint_1_matches_eq_b():
    p = GaitParams.from_winding(head_correction='fixed', correction_gain=1.0,
                                correction_phase=8.28, omega=1.0, **THESIS)
    a = math.pi / 3
    for phase in (0.0, 1.0, 4.0):
        pos, vel = joint_targets(phase, p)
        expected = p.alpha * math.sin(-phase) - a * math.cos(8.28 * BETA9 - phase)
        assert pos[0] == pytest.approx(expected)
        # The other joints are unchanged by the correction.
        assert pos[1] == pytest.approx(p.alpha * math.sin(BETA9 - phase))
    # Hand value at phase 0: 8.28 * 2 pi / 9 = 5.78053 rad = 2 pi - 0.50265, and
    # -(pi / 3) cos(0.50265) = -1.04720 * 0.87631 = -0.91767.
    assert joint_targets(0.0, p)[0][0] == pytest.approx(-0.91767, abs=1e-4)


def test_kinematic_h_is_8_5_for_nine_segments():
    assert serpenoid.kinematic_h(BETA9) == pytest.approx(8.5)
    p = GaitParams.from_winding(head_correction='kinematic', **THESIS)
    pos, _ = joint_targets(0.3, p)
    a = math.pi / 3
    assert pos[0] == pytest.approx(p.alpha * math.sin(-0.3) - a * math.cos(8.5 * BETA9 - 0.3))


def test_positive_omega_wave_travels_head_to_tail():
    p = GaitParams(alpha=0.5, omega=2.0)
    gen = GaitGenerator(p, start_at_rest=False)
    dt = 0.001
    lag_steps = round(BETA9 / 2.0 / dt)   # beta / omega seconds
    hist = np.array([gen.step(dt).positions[:8] for _ in range(3000)])
    # Joint k + 1 repeats joint k, beta / omega later: the wave runs towards the tail.
    for k in range(7):
        assert_allclose(hist[lag_steps:, k + 1], hist[:-lag_steps, k], atol=2e-3)
    # With negative omega the wave runs the other way: joint k repeats joint k + 1.
    gen = GaitGenerator(p.replace(omega=-2.0), start_at_rest=False)
    hist = np.array([gen.step(dt).positions[:8] for _ in range(3000)])
    assert_allclose(hist[lag_steps:, 0], hist[:-lag_steps, 1], atol=2e-3)


def test_velocities_are_the_derivative_of_positions():
    p = GaitParams.from_winding(head_correction='kinematic', omega=3.0, gamma=0.05, **THESIS)
    gen = GaitGenerator(p, start_at_rest=False)
    dt = 1e-4
    prev = gen.step(dt)
    for _ in range(200):
        out = gen.step(dt)
        fd = (out.positions - prev.positions) / dt
        assert_allclose(out.velocities, fd, atol=2e-3 * max(1.0, np.abs(fd).max()))
        prev = out


def test_head_angle_kinematic_constant_thesis_swings_about_9_degrees():
    """Ideal travelling serpenoid: sum joint 1's angle onto the body's link 2 (the oracle)."""
    spread = {}
    fixed = {'correction_gain': 1.0, 'correction_phase': 8.28}
    for name, extra in (('off', {}), ('kinematic', {}), ('fixed', fixed)):
        p = GaitParams.from_winding(head_correction=name, omega=1.25 * math.pi, **extra,
                                    **THESIS)
        heads = [ideal_head_angle(joint_targets(ph, p)[0][0], ph, p.alpha, p.beta_rad)
                 for ph in np.linspace(0.0, 2 * math.pi, 361)]
        spread[name] = math.degrees(max(np.abs(heads)))
    assert spread['off'] == pytest.approx(60.0, abs=0.1)       # the winding angle
    assert spread['kinematic'] < 0.5
    assert 8.0 < spread['fixed'] < 10.5                          # about +-9 deg


def test_exact_joint1_amplitude_beats_thesis_bound():
    alpha, a, g, h = 0.7163, math.pi / 3, 1.0, 8.28
    u = np.linspace(0, 2 * math.pi, 20001)
    sampled = np.max(np.abs(alpha * np.sin(u) - g * a * np.cos(u + h * BETA9)))
    exact = serpenoid.joint1_amplitude(alpha, 0.0, g, a, h, BETA9)
    assert exact == pytest.approx(sampled, rel=1e-6)
    # The thesis's sqrt(alpha^2 + (g a)^2) is wrong here (the phasors are not 90 deg apart).
    assert abs(math.hypot(alpha, g * a) - exact) > 0.1
    assert serpenoid.joint1_amplitude(alpha, 0.2, g, a, h, BETA9) == pytest.approx(exact + 0.2)


@given(alpha=st.floats(0.05, 1.2), gamma=st.floats(-0.3, 0.3), h=st.floats(0.0, 9.0))
def test_max_correction_gain_reaches_the_limit_exactly(alpha, gamma, h):
    limit = math.pi / 2
    a = serpenoid.winding_from_alpha(alpha, BETA9)
    g = serpenoid.max_correction_gain(alpha, gamma, a, h, BETA9, limit)
    if alpha + abs(gamma) <= limit:
        assert serpenoid.joint1_amplitude(alpha, gamma, g, a, h, BETA9) == pytest.approx(
            limit, abs=1e-9)


def test_correction_is_scaled_not_clipped_near_the_limit():
    # alpha 75 deg with a kinematic correction would put joint 1 past 90 deg.
    p = GaitParams(alpha=math.radians(75), head_correction='kinematic', omega=4.0)
    gen = GaitGenerator(p, start_at_rest=False)
    outs = [gen.step(0.01) for _ in range(400)]
    assert all(CORRECTION_SCALED in o.flags for o in outs)
    j1 = np.array([o.positions[0] for o in outs])
    assert np.max(np.abs(j1)) <= math.pi / 2 + 1e-9
    # The waveform is a scaled sinusoid, not a clipped one: its peak touches the limit only
    # at isolated samples, never a plateau.
    assert np.mean(np.abs(j1) > math.pi / 2 - 1e-6) < 0.02
    g = outs[-1].correction_g
    assert 0.0 < g < 1.0
    a = serpenoid.winding_from_alpha(p.alpha, p.beta_rad)
    assert serpenoid.joint1_amplitude(p.alpha, 0.0, g, a, 8.5, p.beta_rad) == pytest.approx(
        math.pi / 2, abs=1e-6)


def test_normalise_gh():
    g, h = serpenoid.normalise_gh(-1.0, 4.0, BETA9)
    assert (g, h) == pytest.approx((1.0, 8.5))
    u = np.linspace(0, 6, 50)
    assert_allclose(-1.0 * np.cos(4.0 * BETA9 - u), g * np.cos(h * BETA9 - u), atol=1e-12)
    assert serpenoid.normalise_gh(1.0, 9.5, BETA9)[1] == pytest.approx(0.5)


@pytest.mark.parametrize('field, value, words', [
    ('alpha', -0.1, ['alpha', '-0.1', '[0, 1.5708]']),
    ('omega', math.nan, ['omega', 'nan', 'finite']),
    ('gait', 'slither', ['gait', 'slither', 'serpentine', 'caterpillar']),
    ('head_correction', 'magic', ['head_correction', 'magic', 'kinematic']),
    ('n_segments', 1, ['n_segments', '1', '[2, 64]']),
    ('correction_phase', 65.0, ['correction_phase', '65.0', '[0, 64]']),
    ('servo_max_speed_rad_s', 0.0, ['servo_max_speed_rad_s', '0.0', '(0, 100]']),
])
def test_params_errors_name_field_value_and_range(field, value, words):
    with pytest.raises(ValueError) as err:
        GaitParams(**{field: value})
    for w in words:
        assert w in str(err.value)


def test_alpha_plus_gamma_beyond_limit_is_rejected():
    with pytest.raises(ValueError, match=r'alpha \+ \|gamma\|'):
        GaitParams(alpha=1.4, gamma=0.3)


def test_starts_straight_and_ramps_in():
    p = GaitParams.from_winding(omega=1.25 * math.pi, head_correction='kinematic', **THESIS)
    gen = GaitGenerator(p)
    first = gen.step(0.02)
    assert_allclose(first.positions, 0.0, atol=0.02)
    outs = [gen.step(0.02) for _ in range(300)]
    assert outs[-1].omega == pytest.approx(1.25 * math.pi)
    assert outs[-1].alpha == pytest.approx(p.alpha)
    # omega's acceleration bounded by omega_accel_rad_s2.
    om = np.array([o.omega for o in outs])
    assert np.max(np.diff(om)) <= p.omega_accel_rad_s2 * 0.02 + 1e-12


def test_gamma_is_fitted_into_the_joint_limit():
    p = GaitParams(alpha=1.2, omega=2.0)
    gen = GaitGenerator(p, start_at_rest=False)
    gen.command(gamma=0.8)        # 1.2 + 0.8 > pi / 2
    outs = [gen.step(0.02) for _ in range(200)]
    assert GAMMA_CLAMPED in outs[-1].flags
    assert outs[-1].gamma == pytest.approx(math.pi / 2 - 1.2)
    assert max(np.max(np.abs(o.positions)) for o in outs) <= math.pi / 2 + 1e-12


def test_command_rejects_nan_and_keeps_targets():
    gen = GaitGenerator(GaitParams(omega=1.0))
    with pytest.raises(ValueError, match='alpha'):
        gen.command(omega=2.0, alpha=math.inf)
    assert gen.targets['omega'] == 1.0


def test_caterpillar_after_blend_follows_its_law():
    p = GaitParams(alpha=0.4, omega=2.0, transition_s=1.0)
    gen = GaitGenerator(p, start_at_rest=False)
    dt = 0.01
    for _ in range(50):
        gen.step(dt)
    gen.set_params(p.replace(gait='caterpillar'))
    outs = [gen.step(dt) for _ in range(200)]
    bound = p.servo_max_speed_rad_s * dt + 1e-12
    prev = None
    for o in outs:
        if prev is not None:
            assert np.max(np.abs(o.positions - prev)) <= bound
        prev = o.positions
    w = [o.caterpillar_weight for o in outs]
    assert w[0] < 0.05 and w[-1] == 1.0 and np.all(np.diff(w) >= -1e-12)
    last = outs[-1]
    bc = 2 * math.pi / 8
    expected = [0.4 * math.sin(k * bc + last.phase) for k in range(8)]
    assert_allclose(last.positions[8:], expected, atol=1e-9)
    assert_allclose(last.positions[:8], 0.0, atol=1e-9)


OPS = st.one_of(
    st.tuples(st.just('omega'), st.floats(-15.0, 15.0)),
    st.tuples(st.just('alpha'), st.floats(-0.5, 2.0)),
    st.tuples(st.just('gamma'), st.floats(-1.0, 1.0)),
    st.tuples(st.just('gait'), st.sampled_from(['serpentine', 'caterpillar'])),
    st.tuples(st.just('head_correction'), st.sampled_from(['off', 'fixed', 'kinematic'])),
    st.tuples(st.just('kn'), st.floats(0.5, 2.0)),
    st.tuples(st.just('correction_phase'), st.floats(0.0, 4.0)),
    st.tuples(st.just('dt'), st.floats(0.0, 0.1)),
)


@settings(max_examples=60, deadline=None)
@given(ops=st.lists(st.tuples(OPS, st.integers(1, 30)), min_size=1, max_size=25),
       speed=st.floats(0.5, 8.0), transition=st.floats(0.0, 2.0))
def test_random_changes_never_step_a_target_beyond_the_servo_bound(ops, speed, transition):
    p = GaitParams(servo_max_speed_rad_s=speed, transition_s=transition, alpha=0.5,
                   omega=2.0, head_correction='kinematic')
    gen = GaitGenerator(p)
    dt = 0.02
    prev = gen.step(dt).positions
    for (kind, value), ticks in ops:
        if kind in ('omega', 'alpha', 'gamma'):
            gen.command(**{kind: value})
        elif kind == 'dt':
            dt = value
        else:
            try:
                p = p.replace(**{kind: value})
            except ValueError:
                continue
            gen.set_params(p)
        for _ in range(ticks):
            out = gen.step(dt)
            assert np.all(np.isfinite(out.positions)) and np.all(np.isfinite(out.velocities))
            assert np.max(np.abs(out.positions - prev)) <= speed * dt + 1e-9
            assert np.max(np.abs(out.positions)) <= p.joint_limit_rad + 1e-12
            prev = out.positions


def test_set_params_cannot_change_n_segments():
    gen = GaitGenerator(GaitParams())
    with pytest.raises(ValueError, match='n_segments'):
        gen.set_params(GaitParams(n_segments=7))


def test_gamma_travels_down_the_body_with_the_wave():
    p = GaitParams(alpha=0.0, omega=2.0, gamma_rate_rad_s=100.0, servo_max_speed_rad_s=100.0)
    gen = GaitGenerator(p, start_at_rest=False)
    gen.step(0.01)
    gen.command(gamma=0.2)
    dt = 0.002
    first = gen.step(dt)
    assert first.positions[0] == pytest.approx(0.2)          # the head's joint at once
    assert first.positions[1] == pytest.approx(0.0, abs=1e-9)  # the next one beta later
    ticks = int(round(BETA9 / 2.0 / dt))
    outs = [gen.step(dt) for _ in range(ticks + 2)]
    assert outs[-1].positions[1] == pytest.approx(0.2, abs=1e-3)
    assert outs[-1].positions[2] < 0.05
    for _ in range(8 * ticks):
        out = gen.step(dt)
    assert_allclose(out.positions[:8], 0.2, atol=1e-9)


def test_gamma_when_standing_still_bends_only_the_leading_joint():
    gen = GaitGenerator(GaitParams(alpha=0.0, omega=0.0, gamma_rate_rad_s=100.0,
                                   servo_max_speed_rad_s=100.0), start_at_rest=False)
    gen.command(gamma=0.1)
    for _ in range(100):
        out = gen.step(0.02)
    assert out.positions[0] == pytest.approx(0.1)
    assert_allclose(out.positions[1:8], 0.0, atol=1e-12)
