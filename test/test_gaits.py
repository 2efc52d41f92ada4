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

"""The gait registry and the gaits' laws: hand formulas, derivatives, switching between them."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest

from snake_gait import gaits, registry
from snake_gait.generator import GaitGenerator, joint_targets
from snake_gait.params import GaitParams

N = 8           # joints per axis of the default 9-segment snake
ALL = ('serpentine', 'caterpillar', 'sidewinding', 'rolling', 'turn_in_place')


def test_every_gait_is_registered_and_accepted_by_params():
    assert set(ALL) <= set(gaits.gait_names())
    for name in gaits.gait_names():
        assert GaitParams(gait=name).gait == name
    with pytest.raises(ValueError, match=r"gait = 'moonwalk' is not allowed.*'sidewinding'"):
        GaitParams(gait='moonwalk')


def test_a_registered_gait_runs_in_the_generator_and_blends_in():
    class Standing:
        """Every yaw joint at alpha: a test gait."""

        def __init__(self, params):
            self.n = params.n_joints

        def waveform(self, phase, omega, alpha, gamma, rates):
            return (np.concatenate((np.full(self.n, alpha), np.zeros(self.n))),
                    np.zeros(2 * self.n))

    gaits.register_gait('test_standing', Standing)
    try:
        p = GaitParams(alpha=0.3, omega=1.0, transition_s=1.0)
        gen = GaitGenerator(p, start_at_rest=False)
        gen.step(0.02)
        gen.set_params(p.replace(gait='test_standing'))
        halfway = [gen.step(0.02) for _ in range(25)][-1]
        assert not np.allclose(halfway.positions[:N], 0.3)      # still blending
        for _ in range(60):
            out = gen.step(0.02)
        assert_allclose(out.positions[:N], 0.3, atol=1e-12)
        assert_allclose(out.positions[N:], 0.0, atol=1e-12)
    finally:
        del gaits._GAITS['test_standing']
        registry._GAITS.remove('test_standing')


def test_register_gait_rejects_a_bad_name():
    with pytest.raises(ValueError, match='gait name'):
        gaits.register_gait('', object)


def _targets(gait, phase, **kw):
    p = GaitParams(gait=gait, **kw)
    return p, joint_targets(phase, p)


@pytest.mark.parametrize('phase', [0.0, 0.7, 2.9, 5.5])
def test_sidewinding_is_the_documented_law(phase):
    p, (pos, vel) = _targets('sidewinding', phase, alpha=0.6, omega=2.0, gamma=0.1,
                             sidewinding_phase_offset_rad=-math.pi / 2,
                             pitch_amplitude_ratio=0.7, sidewinding_kn=1.5)
    arg = np.arange(N) * (2 * math.pi * 1.5 / 9) - phase
    assert_allclose(pos[:N], 0.6 * np.sin(arg) + 0.1, atol=1e-12)
    assert_allclose(pos[N:], 0.42 * np.sin(arg - math.pi / 2), atol=1e-12)
    assert_allclose(vel[:N], -0.6 * 2.0 * np.cos(arg), atol=1e-12)
    assert_allclose(vel[N:], -0.42 * 2.0 * np.cos(arg - math.pi / 2), atol=1e-12)


@pytest.mark.parametrize('phase', [0.0, 1.3, 4.0])
def test_rolling_is_the_same_arc_on_every_joint_turning_at_omega(phase):
    p, (pos, vel) = _targets('rolling', phase, alpha=0.5, omega=-1.5, gamma=0.2)
    assert_allclose(pos[:N], 0.5 * math.sin(phase), atol=1e-12)
    assert_allclose(pos[N:], 0.5 * math.cos(phase), atol=1e-12)
    assert_allclose(np.hypot(pos[:N], pos[N:]), 0.5, atol=1e-12)    # gamma is not used
    assert_allclose(vel[:N], -0.5 * 1.5 * math.cos(phase), atol=1e-12)
    assert_allclose(vel[N:], 0.5 * 1.5 * math.sin(phase), atol=1e-12)


def test_turn_in_place_is_sidewinding_with_the_rear_half_mirrored():
    kw = {'alpha': 0.5, 'omega': 1.0, 'gamma': 0.0}
    _, (side, _) = _targets('sidewinding', 1.1, **kw)
    _, (turn, _) = _targets('turn_in_place', 1.1, **kw)
    _, (mirror, _) = _targets('sidewinding', 1.1, sidewinding_phase_offset_rad=-math.pi / 2,
                              **kw)
    assert_allclose(turn[:N], side[:N], atol=1e-12)             # the same yaw wave
    assert_allclose(turn[N:N + 4], side[N:N + 4], atol=1e-12)   # front half: sidewinding
    assert_allclose(turn[N + 4:], mirror[N + 4:], atol=1e-12)   # rear half: the other side
    assert not np.allclose(turn[N + 4:], side[N + 4:])


@pytest.mark.parametrize('gait', ALL)
def test_velocities_are_the_time_derivative_of_positions(gait):
    # Finite differences of the running generator, alpha ramping: an independent oracle.
    p = GaitParams(gait=gait, alpha=0.5, omega=2.0, servo_max_speed_rad_s=100.0,
                   alpha_rate_rad_s=0.2)
    gen = GaitGenerator(p, start_at_rest=False)
    gen.command(alpha=0.8)
    dt = 1e-4
    outs = [gen.step(dt) for _ in range(3)]
    fd = (outs[2].positions - outs[0].positions) / (2 * dt)
    assert_allclose(outs[1].velocities, fd, atol=2e-4)


@pytest.mark.parametrize('name,value', [('sidewinding_phase_offset_rad', 3.5),
                                        ('pitch_amplitude_ratio', -0.1),
                                        ('pitch_amplitude_ratio', 2.5),
                                        ('sidewinding_kn', 0.0)])
def test_gait_parameters_are_validated_with_their_range(name, value):
    with pytest.raises(ValueError, match=rf'{name} = {value!r} is not allowed'):
        GaitParams(**{name: value})


# ------------------------------------------------------------- switching between any two gaits

_switch = st.tuples(st.sampled_from(ALL),
                    st.floats(-2.0 * math.pi, 2.0 * math.pi),      # omega, rad/s
                    st.floats(0.0, 0.9),                           # alpha, rad
                    st.floats(-0.4, 0.4),                          # gamma, rad
                    st.integers(1, 120))                           # ticks until the next


@settings(max_examples=40, deadline=None)
@given(st.lists(_switch, min_size=1, max_size=6), st.floats(0.2, 3.0))
def test_random_gait_switches_keep_every_joint_within_speed_and_limit(seq, transition_s):
    p = GaitParams(transition_s=transition_s, servo_max_speed_rad_s=6.0, omega_accel_rad_s2=20.0,
                   alpha_rate_rad_s=2.0, gamma_rate_rad_s=2.0)
    gen = GaitGenerator(p)
    dt = 0.02
    prev = gen.step(dt).positions
    max_step = p.servo_max_speed_rad_s * dt + 1e-12
    for gait, omega, alpha, gamma, ticks in seq:
        p = p.replace(gait=gait)
        gen.set_params(p)
        gen.command(omega=omega, alpha=alpha, gamma=gamma)
        for _ in range(ticks):
            out = gen.step(dt)
            assert np.all(np.abs(out.positions - prev) <= max_step)
            assert np.all(np.abs(out.positions) <= p.joint_limit_rad + 1e-12)
            prev = out.positions
    # Held long enough (moving, so that gamma has travelled down the body), the blend is over
    # and the targets are the last gait's own law.
    gen.command(omega=3.0)
    steps = int((transition_s + 4.0) / dt)
    for _ in range(steps):
        out = gen.step(dt)
        assert np.all(np.abs(out.positions - prev) <= max_step)
        prev = out.positions
    steady = p.replace(omega=out.omega, alpha=out.alpha, gamma=min(
        max(out.gamma, -(p.joint_limit_rad - out.alpha)), p.joint_limit_rad - out.alpha))
    expect, _ = joint_targets(out.phase, steady)
    assert_allclose(out.positions, expect, atol=1e-6)


def test_a_switch_takes_transition_s():
    p = GaitParams(alpha=0.4, omega=1.0, transition_s=2.0)
    gen = GaitGenerator(p, start_at_rest=False)
    gen.step(0.02)
    q = p.replace(gait='rolling')
    gen.set_params(q)
    outs = [gen.step(0.02) for _ in range(150)]

    def off_target(o):
        return np.abs(o.positions - joint_targets(o.phase, q.replace(omega=o.omega))[0]).max()

    assert off_target(outs[50]) > 0.05          # 1 s in: between the two gaits
    assert off_target(outs[104]) < 1e-9         # 2.1 s in: rolling


def test_the_heading_hold_and_head_correction_stay_off_in_the_other_gaits():
    # The hold steers by the head's heading while serpentine runs forward; sidewinding
    # travels broadside, where that heading means something else: no trim, no correction.
    from snake_gait.corrections import HeadSensors
    p = GaitParams(gait='sidewinding', alpha=0.5, omega=2.0, head_correction='kinematic',
                   heading_hold=True)
    gen = GaitGenerator(p.replace(head_correction='tuned'), start_at_rest=False)
    for i in range(500):
        out = gen.step(0.02, HeadSensors(0.01 * i, 0.5))     # a heading that keeps turning
    assert gen.heading_trim == 0.0
    assert out.correction == 0.0
    expect, _ = joint_targets(out.phase, p.replace(head_correction='off'))
    assert_allclose(out.positions, expect, atol=1e-9)
