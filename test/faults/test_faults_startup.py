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
Start-up files and names (issue 20): one line naming the file or parameter, exit 1, no traceback.

Each node runs as the process `ros2 run` starts (python -m); the CLI edge cases run the
installed console scripts' main() in process (argparse's exit status).
"""

import pathlib
import subprocess
import sys

from node_process import node_env, run_until
import pytest

pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'snake.yaml'
NODES = {
    'gait_node': 'snake_gait.gait_node',
    'teleop_node': 'snake_gait.teleop_node',
    'sim_node': 'snake_sim.sim_node',
    'driver_node': 'snake_driver.driver_node',
    'target_node': 'snake_seek.target_node',
    'seek_node': 'snake_seek.seek_node',
}


def _run(module, *ros_args):
    r = subprocess.run([sys.executable, '-m', module, '--ros-args', *ros_args],
                       capture_output=True, text=True, timeout=60, env=node_env())
    lines = [ln for ln in (r.stdout + r.stderr).splitlines()
             if ln.strip() and not ln.startswith('pybullet build time')]   # see the report
    return r.returncode, lines, r.stdout + r.stderr


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp('startup')
    (d / 'binary.yaml').write_bytes(b'\xff\xfe\x00\x01' + bytes(range(128, 256)))
    (d / 'utf16.yaml').write_bytes('/**:\n  ros__parameters:\n    n_segments: 9\n'
                                   .encode('utf-16'))
    (d / 'broken.yaml').write_text('alpha_rad: [0.1\n')
    (d / 'shape.yaml').write_text('alpha_rad: [0.1]\nomega_rad_s: [1.0]\nbeta_rad: [1]\n'
                                  'g: [[1.0]]\nh: [[0.0]]\n')
    (d / 'folder').mkdir()
    return d


@pytest.mark.parametrize('node', sorted(NODES))
@pytest.mark.parametrize('name', ['binary.yaml', 'utf16.yaml'])
def test_a_params_file_that_is_not_utf8_is_one_line_and_exit_1(node, name, files):
    path = files / name
    rc, lines, text = _run(NODES[node], '--params-file', str(path))
    assert rc == 1 and len(lines) == 1, text
    assert str(path) in lines[0] and 'UTF-8' in lines[0] and node in lines[0]
    assert 'Traceback' not in text


@pytest.mark.parametrize('node, args, names', [
    ('gait_node', ['-p', 'correction_table:={folder}'], ['correction_table', 'directory']),
    ('gait_node', ['-p', 'correction_table:={broken.yaml}'], ['correction_table', 'YAML']),
    ('gait_node', ['-p', 'correction_table:={shape.yaml}'], ['correction_table',
                                                             'beta_rad = [1]']),
    ('gait_node', ['-p', 'trajectory_topic:=a b'], ['trajectory_topic', 'topic name']),
    ('teleop_node', ['-p', 'gait_node:=bad name!'], ['gait_node', 'node name']),
    ('target_node', ['-p', 'detector_config:={folder}'], ['detector_config', 'directory']),
])
def test_a_bad_file_or_name_at_start_is_one_line_and_exit_1(node, args, names, files):
    args = [a.replace('{folder}', str(files / 'folder'))
            .replace('{broken.yaml}', str(files / 'broken.yaml'))
            .replace('{shape.yaml}', str(files / 'shape.yaml')) for a in args]
    rc, lines, text = _run(NODES[node], *args)
    assert rc == 1 and len(lines) == 1, text
    assert all(n in lines[0] for n in names) and '[FATAL]' in lines[0], lines[0]
    assert 'Traceback' not in text


@pytest.mark.parametrize('argv, code', [
    (['--duration-s', '1e308'], 2),
    (['--omega', '-inf'], 2),          # read as the value, refused as not finite
])
def test_snake_sim_usage_errors_exit_2_and_negative_numbers_are_values(argv, code, capsys):
    from snake_sim.cli.sim import main
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == code
    err = capsys.readouterr().err
    assert 'expected one argument' not in err and argv[0] in err


def test_negative_values_are_taken_as_values():
    import argparse
    from snake_common.cli_support import joined_values
    ap = argparse.ArgumentParser()
    ap.add_argument('--omega', type=float)
    ap.add_argument('--quiet', action='store_true')
    argv = joined_values(ap, ['--omega', '-1e308', '--quiet'])
    assert ap.parse_args(argv).omega == -1e308


def test_snake_tune_refuses_a_grid_with_repeated_values(capsys):
    from snake_sim.cli.tune import main
    with pytest.raises(SystemExit) as e:
        main(['--table', '--omegas', '1,1,1'])
    assert e.value.code == 2 and 'distinct' in capsys.readouterr().err


@pytest.mark.parametrize('name, data', [
    ('bag.mcap', b'\x89MCAP0\r\n' + bytes(range(256)) * 2),      # a damaged MCAP
    ('bag.db3', b'not a database at all'),                         # a damaged sqlite3
])
def test_snake_replay_exits_1_on_a_corrupt_bag_as_the_readme_says_of_run_time_failures(
        name, data, tmp_path):
    pytest.importorskip('rosbags')
    path = tmp_path / name
    path.write_bytes(data)
    r = subprocess.run([sys.executable, '-m', 'snake_sim.cli.replay', str(path), '--out',
                        str(tmp_path / 'out'), '--quiet'],
                       capture_output=True, text=True, timeout=60, env=node_env())
    lines = [ln for ln in r.stderr.splitlines()
             if ln.strip() and not ln.startswith('pybullet build time')]
    assert r.returncode == 1, r.stderr
    assert len(lines) == 1 and lines[0].startswith(f'snake-replay: error: {path}: cannot '
                                                   'read it as a rosbag2'), r.stderr
    assert not (tmp_path / 'out' / 'report.json').exists()


def _own_section(tmp_path, text):
    # A params file that sets keys in gait_node's own section, as a user's file would (the
    # packaged snake.yaml holds only what differs from the defaults).
    path = tmp_path / 'mine.yaml'
    path.write_text('/**:\n  ros__parameters:\n    n_segments: 9\n'
                    f'/**/gait_node:\n  ros__parameters:\n{text}')
    return path


def test_a_p_override_that_the_params_file_shadows_is_named_in_one_warning(tmp_path):
    mine = _own_section(tmp_path, '    rate_hz: 25.0\n')
    rc, text, seen = run_until('snake_gait.gait_node',
                               ['--params-file', str(mine), '-p', 'rate_hz:=20.0'],
                               tmp_path / 'log', 'is shadowed by')
    warned = [ln for ln in text.splitlines() if 'shadowed' in ln]
    assert seen and rc == 0, text
    assert len(warned) == 1 and '[WARN]' in warned[0], text
    assert '-p rate_hz:=20.0' in warned[0] and 'rate_hz = 25.0' in warned[0], text
    assert str(mine) in warned[0] and 'Traceback' not in text


def test_an_override_the_params_file_does_not_set_is_not_warned_about(tmp_path):
    rc, text, seen = run_until('snake_gait.gait_node',
                               ['--params-file', str(CONFIG), '-p', 'rate_hz:=50.0',
                                '-p', 'omega:=0.0'],
                               tmp_path / 'log', 'head correction')
    assert seen and rc == 0, text
    assert 'shadowed' not in text and 'WARN' not in text, text


def test_a_shadowed_override_the_node_would_refuse_is_refused_one_line_exit_1(tmp_path):
    mine = _own_section(tmp_path, '    omega: 3.0\n')
    rc, lines, text = _run('snake_gait.gait_node', '--params-file', str(mine),
                           '-p', 'omega:=nan')
    fatal = [ln for ln in lines if 'FATAL' in ln]
    assert rc == 1 and len(fatal) == 1, text
    assert '-p omega:=nan refused' in fatal[0] and 'omega' in fatal[0], text
    assert 'Traceback' not in text


@pytest.mark.parametrize('node', sorted(NODES))
@pytest.mark.parametrize('args, rule', [(['-r', 'x'], 'remap rule'),
                                        (['-p', 'a b:=1'], 'parameter override rule')])
def test_ros_arguments_rcl_cannot_parse_are_the_nodes_one_fatal_line(node, args, rule):
    rc, lines, text = _run(NODES[node], *args)
    assert rc == 1 and len(lines) == 1, text      # no rcl 'Failed to parse global arguments'
    assert lines[0].startswith(f'[FATAL] [{node}]: cannot start: ') and rule in lines[0]
    assert 'Traceback' not in text


@pytest.mark.parametrize('text', ['joints:\n  a: [1\n', 'joints:\n\ta: 1\n',
                                  'joints:\n  a: 1\n b: 2\n', '"unterminated\n'])
def test_a_calibration_file_with_a_yaml_error_is_one_fatal_line(text, tmp_path):
    path = tmp_path / 'calibration.yaml'
    path.write_text(text)
    rc, lines, out = _run(NODES['driver_node'], '-p', f'calibration_file:={path}',
                          '-p', f'port:={tmp_path / "none"}')
    fatal = [ln for ln in lines if not ln.startswith('[INFO]')]
    assert rc == 1 and len(fatal) == 1, out
    assert 'FATAL' in fatal[0] and str(path) in fatal[0] and 'not valid YAML' in fatal[0], out
    assert 'Traceback' not in out
