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

"""Tuned and feedback head corrections, heading hold, the quasi-static model and the tuner."""

import math

import numpy as np
import pytest

from snake_gait import serpenoid
from snake_gait.adaptive import CorrectionTable, TravelDirection
from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams
from snake_sim.tuning.quasistatic import QuasiStaticParams, QuasiStaticSnake, run_quasistatic
from snake_sim.tuning.tune import kinematic_evaluator, quasistatic_evaluator, thesis_gait, tune_gh
import yaml

BETA9 = 2 * math.pi / 9


def write_table(path, **over):
    data = {'alpha_rad': [0.4, 0.8], 'omega_rad_s': [2.0, 4.0],
            'g': [[1.0, 1.2], [1.1, 1.4]], 'h': [[8.0, 8.4], [8.2, 8.6]],
            'beta_rad': BETA9, 'n_segments': 9}
    data.update(over)
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_table_interpolates_bilinearly_and_clamps(tmp_path):
    table = CorrectionTable.load(write_table(tmp_path / 't.yaml'))
    assert table.lookup(0.4, 2.0) == pytest.approx((1.0, 8.0))
    assert table.lookup(0.8, 4.0) == pytest.approx((1.4, 8.6))
    assert table.lookup(0.6, 3.0) == pytest.approx((1.175, 8.3))
    assert table.lookup(0.6, -3.0) == pytest.approx((1.175, 8.3))    # backwards: |omega|
    assert table.lookup(0.1, 9.0) == pytest.approx((1.2, 8.4))       # clamped to the grid


@pytest.mark.parametrize('over, words', [
    ({'g': [[1.0, 1.2]]}, ['g', '2 x 2']),
    ({'alpha_rad': [0.8, 0.4]}, ['alpha_rad', 'increasing']),
    ({'h': [[8.0, 'x'], [8.2, 8.6]]}, ['t.yaml']),
])
def test_bad_tables_name_the_file_and_key(tmp_path, over, words):
    with pytest.raises(ValueError) as err:
        CorrectionTable.load(write_table(tmp_path / 't.yaml', **over))
    for w in words:
        assert w in str(err.value)


def test_tuned_mode_follows_the_table_live(tmp_path):
    path = write_table(tmp_path / 't.yaml')
    p = GaitParams(alpha=0.4, omega=2.0, head_correction='tuned', correction_table=path)
    gen = GaitGenerator(p, start_at_rest=False)
    out = gen.step(0.02)
    assert (out.correction_g, out.correction_h) == pytest.approx((1.0, 8.0))
    gen.command(alpha=0.6, omega=3.0)
    for _ in range(300):
        out = gen.step(0.02)
    assert (out.correction_g, out.correction_h) == pytest.approx((1.175, 8.3))


def test_tuned_without_a_table_is_a_clear_error(tmp_path):
    # GaitParams checks the name; building the mode (the generator, gait_node) its table.
    p = GaitParams(head_correction='tuned', correction_table=str(tmp_path / 'none.yaml'))
    with pytest.raises(ValueError) as err:
        GaitGenerator(p)
    assert 'tuned' in str(err.value) and 'none.yaml' in str(err.value)


def test_table_for_another_beta_is_refused(tmp_path):
    path = write_table(tmp_path / 't.yaml', beta_rad=1.0)
    with pytest.raises(ValueError, match='snake-tune'):
        GaitGenerator(GaitParams(head_correction='tuned', correction_table=path))
    gen = GaitGenerator(GaitParams())
    with pytest.raises(ValueError, match='snake-tune'):
        gen.set_params(GaitParams(head_correction='tuned', correction_table=path))
    assert gen.params.head_correction == 'off'          # a refused change changes nothing


def test_travel_direction_ignores_the_wave_and_follows_a_turn():
    est = TravelDirection()
    for i in range(2000):
        ph = i * 0.02
        est.update(ph, 0.3 + 0.8 * math.sin(ph) + 0.2 * math.sin(3 * ph + 1.0))
    assert est.estimate() == pytest.approx(0.3, abs=1e-3)
    turn = TravelDirection()
    for i in range(2000):
        ph = i * 0.02
        turn.update(ph, 0.05 * ph + 0.8 * math.sin(ph))
    assert turn.estimate() == pytest.approx(0.05 * ph, abs=5e-3)


def test_quasistatic_no_slip_matches_the_ideal_serpenoid():
    """Uncorrected, the head's peak yaw rate is a * omega; 0.7 body lengths per cycle."""
    omega = 1.25 * math.pi
    m = run_quasistatic(thesis_gait(omega), 9.0, model=QuasiStaticParams(drag_across=1e4))
    assert m['head_yaw_rate_deg_s']['peak'] == pytest.approx(math.degrees(math.pi / 3 * omega),
                                                             rel=0.02)
    lengths_per_cycle = m['speed_m_s'] * (2 * math.pi / omega) / 0.99
    assert lengths_per_cycle == pytest.approx(0.7, rel=0.1)


def test_quasistatic_free_head_is_the_kinematic_oracle():
    """With no side force on the head, the kinematic correction leaves it almost still."""
    free = QuasiStaticParams(drag_across=1e4, head_drag_across=0.0)
    off = run_quasistatic(thesis_gait(1.25 * math.pi), 9.0, model=free)
    kin = run_quasistatic(thesis_gait(1.25 * math.pi, head_correction='kinematic'), 9.0,
                          model=free)
    assert kin['head_yaw_rate_deg_s']['peak'] < off['head_yaw_rate_deg_s']['peak'] / 100


def test_quasistatic_straight_snake_does_not_move():
    body = QuasiStaticSnake()
    v, w = body.velocities(np.zeros(8), np.zeros(8))
    assert np.allclose(v, 0.0) and w == pytest.approx(0.0)


def test_tuner_finds_the_analytic_answer_on_the_kinematic_oracle():
    p = thesis_gait(1.25 * math.pi)
    # Start away from the answer, in the other spelling (g < 0), to test normalising too.
    res = tune_gh(kinematic_evaluator(p), p.beta_rad, seed=(-0.8, 4.3), max_runs=60)
    assert res.g == pytest.approx(1.0, abs=0.01)
    assert res.h == pytest.approx(8.5, abs=0.02)
    assert res.runs <= 60
    assert res.metrics['peak'] < 2.0


def test_tuner_on_the_slip_model_beats_the_kinematic_guess():
    p = thesis_gait(1.25 * math.pi)
    evaluate = quasistatic_evaluator(p, duration_s=6.5)
    seed_peak = evaluate(1.0, serpenoid.kinematic_h(p.beta_rad))['peak']
    res = tune_gh(evaluate, p.beta_rad, max_runs=25)
    assert res.runs <= 25
    assert res.metrics['peak'] < seed_peak / 3
    # Viscous slip moves the optimum the way the simulation notes say: g up, h down.
    assert res.g > 1.0 and res.h < 8.5


def test_heading_hold_cancels_a_miscalibrated_servo():
    common = {'omega': 1.25 * math.pi, 'head_correction': 'feedback',
              'feedback_learning_rate': 0.0}
    drift = {}
    for hold in (False, True):
        m = run_quasistatic(thesis_gait(heading_hold=hold, **common), 30.0, feed_imu=True,
                            joint_offset_rad=0.01)
        drift[hold] = m['heading_drift_deg_per_cycle']
    assert abs(drift[False]) > 3.0
    assert abs(drift[True]) < 0.5


def test_feedback_keeps_joint_1_under_the_servo_speed_and_smooth():
    p = thesis_gait(1.25 * math.pi, head_correction='feedback')
    m = run_quasistatic(p, 12.0, feed_imu=True)
    j1 = m['joint_1']
    dt = 1.0 / 240.0
    speed = np.abs(np.diff(j1)) / dt
    assert speed.max() <= p.servo_max_speed_rad_s + 1e-9
    # No chatter: the joint-1 command has almost no energy above 5 Hz (the gait is 0.625 Hz).
    steady = j1[len(j1) // 2:] - np.mean(j1[len(j1) // 2:])
    spec = np.abs(np.fft.rfft(steady)) ** 2
    freq = np.fft.rfftfreq(len(steady), dt)
    assert spec[freq > 5.0].sum() < 1e-3 * spec.sum()


def test_turn_term_spellings_and_values():
    u = np.linspace(0, 6, 40)
    k, h = serpenoid.normalise_harmonic(2, -0.2, 1.0, BETA9)
    a = np.array([serpenoid.harmonic_term(2, x, 1.0, -0.2, 0.1, 1.0, BETA9)[0] for x in u])
    b = np.array([serpenoid.harmonic_term(2, x, 1.0, k, 0.1, h, BETA9)[0] for x in u])
    assert k == pytest.approx(0.2) and 0.0 <= h < math.pi / BETA9
    assert np.allclose(a, b, atol=1e-12)
    # -k gamma cos(2 (h beta - phase)): at phase = h beta it is -k gamma.
    assert serpenoid.harmonic_term(2, 0.5 * BETA9, 2.0, 0.3, 0.1, 0.5, BETA9)[0] == \
        pytest.approx(-0.03)


def test_tuned_turn_term_follows_gamma_and_vanishes_straight(tmp_path):
    path = write_table(tmp_path / 't.yaml', turn_k=[[0.2, 0.2], [0.2, 0.2]],
                       turn_h=[[0.3, 0.3], [0.3, 0.3]])
    outs = {}
    for gamma in (0.0, 0.1, -0.1):
        p = GaitParams(alpha=0.5, omega=3.0, gamma=gamma, head_correction='tuned',
                       correction_table=path)
        ref = p.replace(head_correction='fixed')
        gen = GaitGenerator(p, start_at_rest=False)
        out = gen.step(0.01)
        g, h = out.correction_g, out.correction_h
        fixed = GaitGenerator(ref.replace(correction_gain=g, correction_phase=h),
                              start_at_rest=False).step(0.01)
        outs[gamma] = out.correction - fixed.correction
    expected = serpenoid.harmonic_term(2, 0.03, 3.0, 0.2, 0.1, 0.3, BETA9)[0]
    assert outs[0.0] == pytest.approx(0.0, abs=1e-12)
    assert outs[0.1] == pytest.approx(expected)
    assert outs[-0.1] == pytest.approx(-expected)


def test_unwrap_grid_keeps_neighbours_on_one_branch():
    from snake_sim.tuning.tune import unwrap_grid
    period = math.pi / BETA9          # 4.5
    grid = unwrap_grid([[0.2, 4.4, 0.1], [4.3, 0.3, 4.6]], period)
    np.testing.assert_allclose(grid, [[0.2, -0.1, 0.1], [-0.2, 0.3, 0.1]], atol=1e-12)


def test_tuned_third_harmonic_term_is_applied_from_the_table(tmp_path):
    path = write_table(tmp_path / 't.yaml', third_k=[[0.03, 0.03], [0.03, 0.03]],
                       third_h=[[0.2, 0.2], [0.2, 0.2]])
    p = GaitParams(alpha=0.5, omega=3.0, head_correction='tuned', correction_table=path)
    out = GaitGenerator(p, start_at_rest=False).step(0.01)
    fixed = GaitGenerator(p.replace(head_correction='fixed', correction_gain=out.correction_g,
                                    correction_phase=out.correction_h),
                          start_at_rest=False).step(0.01)
    a = serpenoid.winding_from_alpha(0.5, BETA9)
    expected = serpenoid.harmonic_term(3, 0.03, 3.0, 0.03, a, 0.2, BETA9)[0]
    assert out.correction - fixed.correction == pytest.approx(expected)
    assert serpenoid.normalise_harmonic(3, -0.1, 0.0, BETA9)[0] == pytest.approx(0.1)
