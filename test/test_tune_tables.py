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

"""snake-tune tables: parallel cells, provenance, the packaged tables per robot."""

import math
import pathlib

import numpy as np
import pytest

from snake_gait import correction_tables
from snake_gait.adaptive import CorrectionTable
from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams
from snake_sim.cli import tune as tune_cli
from snake_sim.tuning import tune
import yaml

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'
DEFAULT_TABLE = CONFIG / 'head_correction_table.yaml'
TINY = ['--table', '--third', '--windings-deg', '60', '--omegas', '3.927,4.712',
        '--max-runs', '4', '--harmonic-max-runs', '2', '--cycles', '2', '--quiet']


def packaged():
    return [DEFAULT_TABLE] + sorted((CONFIG / 'head_correction_tables').glob('*.yaml'))


@pytest.fixture(scope='module')
def tiny_tables(tmp_path_factory):
    """Tune the same tiny table serially and with a pool of two processes."""
    d = tmp_path_factory.mktemp('tables')
    out = {}
    for jobs in (1, 2):
        path = d / f'jobs{jobs}.yaml'
        assert tune_cli.main(TINY + ['--jobs', str(jobs), '--out', str(path)]) == 0
        with open(path) as f:
            out[jobs] = yaml.safe_load(f)
    out['path'] = d / 'jobs2.yaml'
    return out


def test_a_pool_of_two_tunes_the_same_table_as_one_process(tiny_tables):
    one, two = tiny_tables[1], tiny_tables[2]
    for key in ('g', 'h', 'runs', 'peak_deg_s', 'objective_deg_s', 'third_k', 'third_h',
                'third_peak_after_deg_s'):
        assert one[key] == two[key], key
    assert one['runs'] == [[4, 4]] and one['third_runs'] == [[2, 2]]    # the budget, spent
    assert (one['provenance']['gh+third']['jobs'], two['provenance']['gh+third']['jobs']) == \
        (1, 2)
    CorrectionTable.load(str(tiny_tables['path']))     # the tuned mode can read it


def test_the_table_records_what_regenerates_it(tiny_tables):
    data = tiny_tables[2]
    rec = data['provenance']['gh+third']
    assert rec['command'].startswith('snake-tune --table --third')
    assert '--jobs 2' in rec['command']
    for pkg in ('numpy', 'scipy', 'pybullet'):
        assert rec['versions'][pkg], pkg
    assert rec['git_revision'] is None or len(rec['git_revision'].split()[0]) == 40
    assert rec['tuner']['max_runs'] == 4 and rec['tuner']['cycles'] == 2.0
    assert rec['date'][:4].isdigit()
    sim = tune.sim_from_record(data['sim_params'], data['n_segments'])
    assert sim.spacing_m == 0.11 and sim.ground == 'wheels'
    assert data['gait']['beta_rad'] == pytest.approx(2 * math.pi / 9)
    assert (data['n_segments'], data['kn']) == (9, 1.0)


def test_evaluate_reproduces_the_recorded_metrics(tiny_tables, tmp_path):
    path = tmp_path / 't.yaml'
    path.write_text(tiny_tables['path'].read_text())
    assert tune_cli.main(['--evaluate', '--out', str(path), '--jobs', '1', '--quiet']) == 0
    with open(path) as f:
        again = yaml.safe_load(f)
    # The simulation is deterministic: the same (g, h) give the same objective.
    assert again['objective_deg_s'] == tiny_tables[2]['objective_deg_s']
    assert 'evaluate' in again['provenance']


def test_a_term_added_later_keeps_the_rest_of_the_table(tiny_tables, tmp_path):
    path = tmp_path / 't.yaml'
    path.write_text(tiny_tables['path'].read_text())
    assert tune_cli.main(['--turning', '--harmonic-max-runs', '2', '--cycles', '2', '--quiet',
                          '--out', str(path)]) == 0
    with open(path) as f:
        data = yaml.safe_load(f)
    before = tiny_tables[2]
    for key in ('g', 'h', 'third_k', 'third_h', 'objective_deg_s'):
        assert data[key] == before[key], key
    assert data['turn_runs'] == [[2, 2]]
    assert set(data['provenance']) == {'gh+third', 'turn'}
    table = CorrectionTable.load(str(path))
    assert 'turn' in table.terms and 'third' in table.terms


def reevaluate(path, i, j):
    """Run one cell of the table at path with the current code; return (recorded, now)."""
    with open(path) as f:
        data = yaml.safe_load(f)
    n = data['n_segments']
    gait = GaitParams(n_segments=n, kn=data['kn'], alpha=data['alpha_rad'][i],
                      omega=data['omega_rad_s'][j])
    sim = tune.sim_from_record(data['sim_params'], n)
    tuner = tune_cli.table_tuner(data)
    evaluate = tune.pybullet_evaluator(gait, sim, cycles=tuner.get('cycles', 3.0),
                                       pipeline=tuner.get('pipeline', False),
                                       actuation=tuner.get('actuation', 'ideal'),
                                       actuation_baud=tuner.get('actuation_baud', 0))
    m = evaluate(data['g'][i][j], data['h'][i][j])
    return data, m


def thesis_cell(data):
    """Return the (i, j) of the cell nearest the thesis gait (a = 60 deg, omega 1.25 pi)."""
    beta = data['beta_rad']
    alpha = 2.0 * math.radians(60.0) * math.sin(beta / 2.0)
    i = int(np.argmin(np.abs(np.array(data['alpha_rad']) - alpha)))
    j = int(np.argmin(np.abs(np.array(data['omega_rad_s']) - 1.25 * math.pi)))
    return i, j


@pytest.mark.parametrize('path', packaged(), ids=lambda p: p.name)
def test_the_shipped_table_still_matches_the_code(path):
    """
    One cell of each shipped table, re-run: its metric must be what the table recorded.

    If this fails, the simulation or the gait changed under the table: re-tune it
    (the command is in the table's provenance) or run snake-tune --evaluate on it.
    """
    with open(path) as f:
        i, j = thesis_cell(yaml.safe_load(f))
    data, m = reevaluate(path, i, j)
    assert m['objective'] == pytest.approx(data['objective_deg_s'][i][j], rel=0.02)
    assert m['peak'] == pytest.approx(data['peak_deg_s'][i][j], rel=0.05)


@pytest.mark.parametrize('n', [7, 9, 12])
def test_tuned_mode_finds_the_packaged_table_for_the_robot(n):
    p = GaitParams.from_winding(a=math.pi / 3, n_segments=n, omega=1.25 * math.pi,
                                head_correction='tuned')
    path = correction_tables.table_for(p)
    assert path is not None, f'no packaged table for n_segments {n}'
    with open(path) as f:
        data = yaml.safe_load(f)
    assert data['n_segments'] == n
    assert data['beta_rad'] == pytest.approx(p.beta_rad, abs=1e-9)
    if n == 9:
        assert pathlib.Path(path).name == 'head_correction_table.yaml'    # the default
    out = GaitGenerator(p, start_at_rest=False).step(0.02)
    table = CorrectionTable.load(path)
    assert (out.correction_g, out.correction_h) == pytest.approx(
        table.lookup(p.alpha, p.omega))


def test_no_packaged_table_for_another_robot_and_the_override_wins(tmp_path):
    assert correction_tables.find_table(10, 2 * math.pi / 10) is None
    assert correction_tables.find_table(9, 2 * 2 * math.pi / 9) is None      # kn 2
    mine = tmp_path / 'mine.yaml'
    assert correction_tables.find_table(9, 2 * math.pi / 9, str(mine)) == str(mine)


def test_a_table_tuned_on_another_geometry_warns():
    said = []
    path = correction_tables.find_table(9, 2 * math.pi / 9, geometry={'spacing_m': 0.15},
                                        warn=said.append)
    assert path is not None and len(said) == 1
    assert 'spacing_m' in said[0] and '0.15' in said[0]
    said.clear()
    correction_tables.find_table(9, 2 * math.pi / 9, geometry={'spacing_m': 0.11},
                                 warn=said.append)
    assert said == []


@pytest.mark.parametrize('argv, words', [
    (['--table', '--jobs', '-1'], ['--jobs']),
    (['--table', '--sim', 'wingspan_m=2'], ['wingspan_m', 'SimParams']),
    (['--table', '--max-runs', '0'], ['--max-runs']),
    (['--table', '--cycles', '1'], ['cycles']),
])
def test_bad_tuner_options_are_refused_with_the_reason(argv, words, capsys):
    with pytest.raises(SystemExit) as ex:
        tune_cli.main(argv)
    assert ex.value.code == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err


def test_pipeline_option_runs_through_the_pipeline_or_says_it_cannot(capsys):
    import inspect
    from snake_sim.evaluation.episode import run_episode
    if 'pipeline' not in inspect.signature(run_episode).parameters:
        with pytest.raises(SystemExit):
            tune_cli.main(['--table', '--pipeline', '--quiet'])
        assert 'pipeline' in capsys.readouterr().err
        return
    gait = GaitParams.from_winding(a=math.pi / 3, omega=1.25 * math.pi)
    plain = tune.pybullet_evaluator(gait, cycles=2.0)(1.0, 8.36)
    piped = tune.pybullet_evaluator(gait, cycles=2.0, pipeline=True)(1.0, 8.36)
    # 50 Hz commands followed by the servos: another head motion, not the same run.
    assert piped['objective'] != pytest.approx(plain['objective'], rel=1e-3)
    assert 0.0 < piped['objective'] < 3.0 * plain['objective']


def test_actuation_tunes_through_the_robots_command_path(capsys):
    # --actuation ssc32: each run goes through the driver's chain and link and the board model
    # (the robot's path), not the simulation's ideal one; the table records it.
    from snake_sim.physics.params import SimParams
    gait = GaitParams.from_winding(a=math.pi / 3, omega=1.25 * math.pi)
    sim = SimParams(servo_profile='hs422')
    ideal = tune.pybullet_evaluator(gait, sim, cycles=2.0, pipeline=True)(1.0, 8.15)
    board = tune.pybullet_evaluator(gait, sim, cycles=2.0, pipeline=True, actuation='ssc32',
                                    actuation_baud=115200)(1.0, 8.15)
    assert board['objective'] != pytest.approx(ideal['objective'], rel=1e-3)
    s = tune.TunerSettings(pipeline=True, actuation='ssc32', actuation_baud=115200)
    assert s.as_dict()['actuation'] == 'ssc32' and s.as_dict()['actuation_baud'] == 115200
    with pytest.raises(ValueError, match='actuation.*needs pipeline'):
        tune.TunerSettings(actuation='ssc32')
    with pytest.raises(ValueError, match='actuation'):
        tune.TunerSettings(pipeline=True, actuation='pca9685')
    with pytest.raises(SystemExit):
        tune_cli.main(['--actuation', 'lx16a', '--quiet'])       # without --pipeline
    assert 'needs pipeline' in capsys.readouterr().err
