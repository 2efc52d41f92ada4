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
Fault classes of issue 11 on the pure cores and the command-line tools (no rclpy).

Finite inputs that overflow in arithmetic, quadratic checks, strings in a calibration file,
head_correction read by YAML as a bool, the CLIs' errors and exit codes, bootstrap's apt
lock. The nodes are driven with the same inputs in test_faults_nodes.py.
"""

import math
import os
import pathlib
import re
import subprocess
import sys
import time

import pytest
from snake_common.joints import joint_names
from snake_description.cli import main as urdf_main
from snake_driver.calibration import CalibrationError, parse_calibration
from snake_driver.cli import main as servo_main
from snake_gait.commands import JointCommandRejected, MAX_MESSAGE_NAMES
from snake_gait.commands import parse_gait_command, parse_joint_targets, twist_to_command
from snake_gait.demo import main as demo_main
from snake_gait.params import GaitParams
from snake_sim.cli.replay import main as replay_main
from snake_sim.cli.results import main as results_main
from snake_sim.cli.sim import main as sim_main
from snake_sim.cli.tune import main as tune_main

ROOT = pathlib.Path(__file__).resolve().parents[2]
NAMES = joint_names(9)
INDEX = {n: i for i, n in enumerate(NAMES)}
BIG = 1.7976931348623157e308


# ------------------------------------------------------------ finite inputs that overflow

@pytest.mark.parametrize('x', [BIG, -BIG, 1e300])
def test_cmd_vel_whose_product_with_the_gain_overflows_is_rejected(x):
    parsed = twist_to_command(x, 0.0, 9.07, 0.37)
    if math.isfinite(x * 9.07):
        assert math.isfinite(parsed.values['omega'])   # finite: the gait clamps it
    else:
        assert parsed.values == {} and 'overflows' in parsed.error and 'linear.x' in parsed.error


def test_joint_command_velocity_is_clamped_so_any_extrapolation_stays_finite():
    got = parse_joint_targets(['joint_1_yaw', 'joint_2_yaw'], [BIG, -1.0], [BIG, -BIG], INDEX,
                              limit_rad=math.pi / 2)
    assert got.positions == [math.pi / 2, -1.0]
    assert got.velocities == [100.0, -100.0]
    assert all(math.isfinite(p + v * 1.0) for p, v in zip(got.positions, got.velocities))


# ------------------------------------------------------------ quadratic checks

def test_a_message_larger_than_any_robot_is_rejected_by_its_size_first():
    names = [f'n{i}' for i in range(10 ** 5)] + ['n0']
    t0 = time.perf_counter()
    parsed = parse_gait_command(names, [0.0] * len(names))
    with pytest.raises(JointCommandRejected) as e:
        parse_joint_targets(names, [0.0] * len(names), [], INDEX)
    elapsed = time.perf_counter() - t0
    assert 'more than any robot' in parsed.error and e.value.reason == 'too_large'
    assert elapsed < 0.5     # the quadratic check took over 100 s for this message


def test_duplicate_check_is_linear_at_the_largest_allowed_message():
    names = NAMES * (MAX_MESSAGE_NAMES // len(NAMES))
    assert len(names) == MAX_MESSAGE_NAMES
    with pytest.raises(JointCommandRejected, match='more than once: joint_1_pitch'):
        parse_joint_targets(names, [0.0] * len(names), [], dict.fromkeys(NAMES, 0))
    assert 'more than once' in parse_gait_command(['omega'] * 128, [0.0] * 128).error


@pytest.mark.sim
@pytest.mark.xfail(strict=True, reason='open finding: the PyBullet servo caps its motor speed, '
                   'not the joint speed; neighbouring joints drive a joint to ~2x '
                   'servo_max_speed_rad_s when the targets jump every 20 ms')
def test_simulated_joints_never_exceed_the_servo_speed_under_jumping_targets():
    import numpy as np
    from snake_sim.physics.params import SimParams
    from snake_sim.physics.sim import SnakeSim
    rng = np.random.default_rng(1)
    sim = SnakeSim(SimParams(objects=()))
    try:
        n = len(sim.joint_names)
        fastest = 0.0
        for _ in range(200):
            sim.set_joint_targets(rng.uniform(-1.5, 1.5, n) * (rng.random(n) < 0.5))
            for _ in range(5):
                sim.step()
                fastest = max(fastest, float(np.abs(sim.joint_velocities).max()))
    finally:
        sim.close()
    assert fastest <= 1.1 * sim.params.servo_max_speed_rad_s, fastest


# ------------------------------------------------------------ strings in a calibration

def _cal():
    return {'defaults': {'neutral_us': 1500.0, 'us_per_rad': 572.958, 'min_us': 600.0,
                         'max_us': 2400.0},
            'joints': {n: {'channel': i} for i, n in enumerate(NAMES)}}


@pytest.mark.parametrize('where, key, value', [
    ('defaults', 'servo_max_speed_rad_s', '6.0'),
    ('defaults', 'min_us', '600'),
    ('defaults', 'max_us', '2400'),
    ('joints', 'neutral_us', '1500'),
    ('joints', 'channel', '3'),
    ('joints', 'pulse_at_plus_90_us', '2400'),
    ('joints', 'us_per_rad', True),
])
def test_a_quoted_number_in_a_calibration_names_its_key(where, key, value):
    data = _cal()
    if where == 'defaults':
        data['defaults'][key] = value
        expect = f'defaults.{key} = {value!r}'
    else:
        data['joints']['joint_3_yaw'][key] = value
        if key == 'pulse_at_plus_90_us':
            data['joints']['joint_3_yaw']['pulse_at_minus_90_us'] = 600.0
        expect = f'joints.joint_3_yaw.{key} = {value!r}'
    with pytest.raises(CalibrationError) as e:
        parse_calibration(data, NAMES, 'robot.yaml')
    text = str(e.value)
    assert text.startswith('robot.yaml: ') and expect in text
    assert 'integer' in text if key == 'channel' else 'a number' in text


# ------------------------------------------------------------ head_correction: off as a bool

def test_head_correction_false_means_off_and_true_is_refused_with_the_modes():
    assert GaitParams(head_correction=False).head_correction == 'off'
    with pytest.raises(ValueError, match=r'head_correction = True .* off, fixed, kinematic'):
        GaitParams(head_correction=True)


# ------------------------------------------------------------ CLI errors

def _usage(main, argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and 'Traceback' not in err
    lines = [ln for ln in err.splitlines() if 'error:' in ln]
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize('main, argv, words', [
    (demo_main, ['--omega', '100'], ['--omega', '[-18.8496, 18.8496] rad/s']),
    (demo_main, ['--duration-s', '1e12'], ['--duration-s', '(0, 600] s']),
    (servo_main, ['--baud', '-5', 'centre'], ['--baud', '-5', 'bit/s']),
    (servo_main, ['move', 'joint_1_yaw', 'nan'], ['degrees', 'finite']),
    (servo_main, ['pulse', '99', '1500'], ['channel 99 is not on a ssc32 board', '0 .. 31']),
    (servo_main, ['sweep', 'joint_1_yaw', '--cycles', '-1'], ['--cycles', 'positive']),
    (servo_main, ['sweep', 'joint_1_yaw', '--amplitude-deg', '500'], ['(0, 180] deg']),
    (sim_main, ['--alpha-deg', '200'], ['--alpha-deg 200 is not allowed', '[0, 90] deg']),
    (sim_main, ['--alpha-deg', '60', '--gamma-deg', '40'], ['100 deg', 'joint limit, 90 deg']),
    (urdf_main, ['--joint-limit-deg', '200'], ['--joint-limit-deg 200', '(0, 180] deg']),
    (tune_main, ['--omega', 'nan'], ['--omega']),
    (tune_main, ['--alpha-deg', '200'], ['200 is not allowed', '[0, 90] deg']),
    (replay_main, ['no_such_bag'], ['no_such_bag']),
])
def test_cli_usage_errors_are_one_line_exit_2_in_the_units_typed(main, argv, words, capsys):
    line = _usage(main, argv, capsys)
    for w in words:
        assert w in line
    assert not re.search(r'\d\.\d{7,}', line), f'no 16-digit radians: {line}'


@pytest.mark.parametrize('main, argv', [
    (demo_main, ['--out', '{file}/sub', '--duration-s', '0.1']),
    (results_main, ['--out', '{file}/sub', '--quick']),
    (sim_main, ['--out', '{file}/sub', '--duration-s', '0.1', '--no-camera']),
    (urdf_main, ['--out', '{file}/robot.urdf']),
    # The folder is checked before the first simulation run, so this costs no runs.
    (tune_main, ['--table', '--alphas-deg', '20', '--omegas', '3', '--max-runs', '1',
                 '--out', '{file}/table.yaml']),
])
def test_cli_output_under_a_file_is_one_line_exit_1(main, argv, tmp_path, capsys):
    afile = tmp_path / 'afile'
    afile.write_text('')
    assert main([a.format(file=afile) for a in argv]) == 1
    err = capsys.readouterr().err
    assert 'Traceback' not in err and str(afile) in err and 'error' in err.lower()


@pytest.mark.parametrize('module, argv, code', [
    ('snake_driver.cli', ['--baud', '-5', 'centre'], 2),
    ('snake_gait.demo', ['--duration-s', '1e12'], 2),
    ('snake_driver.cli', ['--port', '/nonexistent/tty', '--timeout-s', '0.2', 'centre'], 1),
])
def test_console_scripts_answer_in_one_line_without_a_traceback(module, argv, code):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, '-m', module] + argv, capture_output=True,
                          text=True, env=env, timeout=60)
    assert proc.returncode == code
    assert 'Traceback' not in proc.stderr
    assert len([ln for ln in proc.stderr.splitlines() if 'error:' in ln]) == 1, proc.stderr


def test_bootstrap_waits_for_the_apt_lock_and_says_so():
    text = (ROOT / 'tools' / 'bootstrap.sh').read_text()
    calls = [ln for ln in text.splitlines() if re.match(r'\s*apt-get ', ln)]
    assert calls and all('"${lock[@]}"' in ln for ln in calls)
    assert 'DPkg::Lock::Timeout=600' in text and 'waiting for it' in text
