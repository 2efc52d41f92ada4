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

"""What a user meets at the command line: two-line errors, hidden old flags, no banners."""

import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest
from snake_common.renamed import RENAMED
from snake_description.cli import main as urdf_main
from snake_driver.cli import main as servo_main
from snake_gait.demo import main as gait_demo_main
from snake_seek.pick import main as pick_main
from snake_sim.cli.replay import main as replay_main
from snake_sim.cli.results import main as results_main
from snake_sim.cli.sim import main as sim_main
from snake_sim.cli.tune import main as tune_main
from snake_sim.evaluation.gait_survey import main as survey_main
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLIS = {'snake-sim': sim_main, 'snake-tune': tune_main, 'snake-replay': replay_main,
        'snake-results': results_main, 'snake-urdf': urdf_main, 'snake-servo': servo_main,
        'snake-seek-pick': pick_main, 'snake-gait-demo': gait_demo_main,
        'python -m snake_sim.evaluation.gait_survey': survey_main}


def _two_line_error(capsys, prog, exc):
    assert exc.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2, err
    assert err[0].startswith(f'{prog}: error: ')
    assert err[1] == f"try '{prog} --help' for the options"
    return err[0]


@pytest.mark.parametrize('prog', sorted(CLIS))
def test_a_bad_option_is_two_lines_not_the_usage_block(prog, capsys):
    with pytest.raises(SystemExit) as e:
        CLIS[prog](['--no-such-option'])
    line = _two_line_error(capsys, prog, e)
    # Commands with required arguments name those first; the others the option.
    assert '--no-such-option' in line or 'the following arguments are required' in line


@pytest.mark.parametrize('prog, args, text', [
    ('snake-sim', ['--omega', 'fast'], "argument --omega: 'fast' is not a number"),
    ('snake-gait-demo', ['--duration-s', '0'], "'0' must be a positive number"),
    ('snake-servo', ['centre', '--baud', 'x'], None),
    ('snake-seek-pick', ['frame.png'], 'the following arguments are required: --roi'),
])
def test_a_bad_value_is_two_lines(prog, args, text, capsys):
    with pytest.raises(SystemExit) as e:
        CLIS[prog](args)
    sub = 'snake-servo centre' if args[0] == 'centre' else prog   # a subcommand's own prog
    line = _two_line_error(capsys, sub, e)
    assert text is None or text in line


def test_the_console_script_prints_two_lines():
    script = shutil.which('snake-sim', path=os.path.dirname(sys.executable))
    if script is None:
        pytest.skip('snake-sim is not installed beside this python (pip install -e .)')
    proc = subprocess.run([script, '--duration-s', 'x'], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2 and proc.stdout == ''
    assert proc.stderr.splitlines() == [
        "snake-sim: error: argument --duration-s: 'x' is not a number",
        "try 'snake-sim --help' for the options"]


@pytest.mark.parametrize('prog', sorted(CLIS))
def test_old_flag_names_are_not_in_help(prog, capsys):
    with pytest.raises(SystemExit) as e:
        CLIS[prog](['--help'])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for old in (k for k in RENAMED if k.startswith('--')):
        assert not re.search(rf'(?<![\w-]){re.escape(old)}(?![\w-])', text), old


def test_seek_pick_sizes_have_units_and_the_old_names_are_refused(tmp_path, capsys):
    import cv2
    import numpy as np
    img = np.full((60, 80, 3), 200, np.uint8)
    img[20:40, 30:45] = (20, 20, 200)                         # a red patch (BGR)
    path = str(tmp_path / 'frame.png')
    cv2.imwrite(path, img)
    out = tmp_path / 'can.yaml'
    assert pick_main([path, '--roi', '30,20,15,20', '--height-m', '0.2', '--width-m', '0.1',
                      '--out', str(out)]) == 0
    doc = yaml.safe_load(out.read_text())
    assert (doc['target_height_m'], doc['target_width_m']) == (0.2, 0.1)
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:   # the old name: an error naming the new one
        pick_main([path, '--roi', '30,20,15,20', '--height', '0.3', '--out', str(out)])
    assert e.value.code == 2 and '--height-m' in capsys.readouterr().err


def test_snake_urdf_flags_carry_their_units_and_the_old_names_say_the_new(capsys):
    from snake_description.cli import main as urdf_main
    assert urdf_main(['--spacing-m', '0.12', '--segment-mass-kg', '0.3',
                      '--joint-limit-deg', '80']) == 0
    assert '<robot name="snake">' in capsys.readouterr().out
    for old, new in (('--spacing', '--spacing-m'), ('--segment-mass', '--segment-mass-kg'),
                     ('--joint-limit', '--joint-limit-deg')):
        with pytest.raises(SystemExit) as e:
            urdf_main([old, '0.1'])
        assert e.value.code == 2
        assert f'{old} was renamed: use {new}' in capsys.readouterr().err


def test_seek_refuses_no_camera_in_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        sim_main(['--task', 'seek', '--no-camera', '--out', str(tmp_path / 'seek')])
    line = _two_line_error(capsys, 'snake-sim', e)
    assert '--task seek' in line and '--no-camera' in line
    assert not (tmp_path / 'seek').exists()


def test_servo_options_may_follow_the_subcommand(tmp_path, capsys):
    from emulators import PtyPort, Ssc32Emulator
    emu = Ssc32Emulator()
    port = PtyPort(emu, tmp_path / 'ttyAfter')
    try:
        assert servo_main(['centre', '--port', port.path, '--speed-deg-s', '300']) == 0
        assert [emu.position_us(c) for c in range(16)] == [1500.0] * 16
        assert servo_main(['move', 'joint_2_yaw', '20', '--port', port.path]) == 0
        assert emu.position_us(1) == pytest.approx(1700.0, abs=1)     # joint_2_yaw
    finally:
        port.close()
    assert 'neutral' in capsys.readouterr().out
    # Given after the subcommand, an option wins over the same one given before it.
    assert servo_main(['--port', port.path, 'centre', '--port', str(tmp_path / 'none'),
                       '--timeout-s', '0.3']) == 1
    assert str(tmp_path / 'none') in capsys.readouterr().err


def test_tune_writes_one_gait_to_out(tmp_path, capsys):
    out = tmp_path / 'sub' / 'my_gait.yaml'
    assert tune_main(['--backend', 'kinematic', '--max-runs', '3', '--quiet', '--omega', '3.0',
                      '--out', str(out)]) == 0
    assert f'wrote {out}' in capsys.readouterr().out
    text = out.read_text()
    doc = yaml.safe_load(text)
    assert list(doc) == ['/**/gait_node']          # a params file: nodes only
    params = doc['/**/gait_node']['ros__parameters']
    assert params['head_correction'] == 'fixed'
    assert isinstance(params['correction_gain'], float)
    assert isinstance(params['correction_phase'], float)
    assert '# tuned_for: {n_segments: 9, kn: 1.0' in text and 'omega_rad_s: 3.0}' in text
    assert f'--correction-gain {params["correction_gain"]:.5f}' in text


def test_tune_out_that_cannot_be_written_fails_before_tuning(tmp_path, capsys):
    blocker = tmp_path / 'file'
    blocker.write_text('')
    assert tune_main(['--backend', 'kinematic', '--max-runs', '3', '--quiet',
                      '--out', str(blocker / 'x.yaml')]) == 1
    captured = capsys.readouterr()
    assert 'is a file, not a folder' in captured.err and 'run ' not in captured.out


def _run_python(code):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          env=env, timeout=120, cwd=str(ROOT))


def test_no_pybullet_banner():
    proc = _run_python('import snake_sim.physics.sim, snake_sim.physics.scene\n'
                       'from snake_sim.physics.bullet import pybullet\n'
                       'c = pybullet.connect(pybullet.DIRECT); pybullet.disconnect(c)\n'
                       'print("ok")')
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == 'ok\n'
    assert 'pybullet build time' not in proc.stderr
    # What it hides: pybullet imported on its own prints it.
    plain = _run_python('import pybullet')
    assert 'pybullet build time' in plain.stderr + plain.stdout


def test_a_run_prints_no_banner_and_no_warning(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'snake_sim.cli.sim', '--duration-s', '5',
                           '--no-camera', '--no-bag', '--no-video', '--quiet',
                           '--omega-accel-rad-s2', '10', '--alpha-rate-rad-s', '2',
                           '--out', str(tmp_path)], capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ''
    assert proc.stdout == f'wrote {tmp_path / "report.json"}\n'


def test_the_bootstrap_warning_filter_is_valid_and_names_the_module():
    # tools/bootstrap.sh hides setuptools' InformationOnly warning of an editable install
    # by the module that issues it; a filter Python cannot parse would print a warning.
    text = (ROOT / 'tools' / 'bootstrap.sh').read_text()
    (flt,) = re.findall(r"PYTHONWARNINGS='([^']+)'", text)
    ew = pytest.importorskip('setuptools.command.editable_wheel')   # bootstrap's setuptools
    assert flt.split(':')[3] == ew.__name__
    assert 'InformationOnly' in (ROOT / pathlib.Path(ew.__file__)).read_text()
    proc = subprocess.run([sys.executable, '-c', 'import warnings, setuptools.command.'
                           'editable_wheel as m; warnings.warn_explicit("x", UserWarning, '
                           '"f", 1, module=m.__name__); print("ok")'],
                          capture_output=True, text=True, env=dict(os.environ,
                                                                   PYTHONWARNINGS=flt),
                          timeout=60)
    assert proc.stdout == 'ok\n' and proc.stderr == ''


def test_the_revision_comes_from_git_in_a_clone_and_from_the_sdist_file(tmp_path):
    from snake_common import resources
    rev = resources.source_revision()
    if shutil.which('git') and (ROOT / '.git').exists():
        head = subprocess.run(['git', 'rev-parse', 'HEAD'], cwd=ROOT, capture_output=True,
                              text=True).stdout.strip()
        assert rev is not None and rev.startswith(head)
    # An unpacked sdist: no git, the REVISION file setup.py wrote.
    pkg = tmp_path / 'snake_robot-0.1.0' / 'snake_common'
    pkg.mkdir(parents=True)
    shutil.copy(resources.__file__, pkg / 'resources.py')
    (pkg / '__init__.py').write_text('')
    (pkg.parent / 'package.xml').write_text('<package/>')
    (pkg / 'REVISION').write_text('0123abc\n')
    code = ('import sys; sys.path.insert(0, sys.argv[1]); '
            'import snake_common.resources as r; print(r.source_revision())')
    env = {k: v for k, v in os.environ.items() if not k.startswith('GIT_')}
    env['GIT_CEILING_DIRECTORIES'] = str(tmp_path)
    proc = subprocess.run([sys.executable, '-c', code, str(pkg.parent)], capture_output=True,
                          text=True, env=env, timeout=60, cwd=str(tmp_path))
    assert proc.stdout.strip() == '0123abc', proc.stderr


def test_results_page_names_the_table_revision():
    from snake_gait.adaptive import load_table
    from snake_sim.cli.results import table_revision
    rev = table_revision(load_table('').meta)
    assert rev and rev != 'None'
