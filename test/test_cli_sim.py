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

"""snake-sim: a report with finite values, plots, video, a readable bag; clear errors."""

import json
import math
import os
import pathlib
import subprocess
import sys

import pytest

from snake_sim.cli import sim as cli

pytestmark = pytest.mark.sim
REQUIRED = ('head_yaw_rate_deg_s.peak', 'head_yaw_rate_deg_s.rms', 'speed_m_s',
            'body_lengths_per_cycle', 'heading_drift_deg_per_cycle',
            'camera_shift_px_per_frame.rms', 'real_time_factor')
FAST_RAMP = ['--omega-accel-rad-s2', '10', '--alpha-rate-rad-s', '2']   # short episodes


def value(report, dotted):
    node = report
    for part in dotted.split('.'):
        node = node[part]
    return node


def test_run_writes_report_plots_video_and_bag(tmp_path, capsys):
    out = tmp_path / 'res'
    rc = cli.main(['--duration-s', '5.5', '--omega', '3.9', '--alpha-deg', '41', '--correction',
                   'kinematic', '--camera-size-px', '64x48', '--camera-rate-hz', '15',
                   '--out', str(out), '--quiet'] + FAST_RAMP)
    assert rc == 0
    report = json.loads((out / 'report.json').read_text())
    for key in REQUIRED:
        v = value(report, key)
        assert isinstance(v, float) and math.isfinite(v), key
    assert report['params']['gait']['head_correction'] == 'kinematic'
    assert report['params']['gait']['alpha'] == pytest.approx(math.radians(41))
    assert report['window']['cycles'] >= 1
    assert value(report, 'head_yaw_rate_deg_s.peak') < 60.0     # corrected
    for f in ('head_yaw_rate.png', 'paths.png', 'head_camera.mp4'):
        assert (out / f).stat().st_size > 1000, f

    from rosbags.rosbag2 import Reader
    with Reader(out / 'bag') as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert topics['/snake/joint_states'] == 'sensor_msgs/msg/JointState'
    assert topics['/snake/head_camera/image_raw'] == 'sensor_msgs/msg/Image'
    for t in ('/snake/joint_commands', '/snake/odom', '/snake/head/imu', '/snake/gait/state',
              '/snake/head_camera/camera_info', '/tf'):
        assert counts[t] > 0, t
    assert counts['/snake/head_camera/image_raw'] == pytest.approx(15 * 5.5, abs=2)


def test_compare_writes_the_side_by_side(tmp_path, capsys):
    out = tmp_path / 'res'
    rc = cli.main(['--compare', '--duration-s', '5.5', '--camera-size-px', '48x36',
                   '--camera-rate-hz', '10', '--no-bag', '--out', str(out), '--quiet']
                  + FAST_RAMP)
    assert rc == 0
    summary = json.loads((out / 'compare' / 'report.json').read_text())
    assert summary['runs'] == ['uncorrected', 'corrected']
    assert summary['table']['head_yaw_rate_deg_s.peak']['ratio'] > 5.0
    index = (out / 'compare' / 'index.md').read_text()
    assert '| `head_yaw_rate_deg_s.peak` |' in index
    assert (out / 'compare' / 'camera_side_by_side.mp4').stat().st_size > 1000
    assert (out / 'uncorrected' / 'report.json').exists()
    assert 'compare/index.md' in capsys.readouterr().out


def test_pipeline_with_the_realistic_profile_runs_as_the_nodes_do(tmp_path):
    # The demo's path: 50 Hz gait commands, the late, noisy, gyro-only IMU and the LX-16A
    # servo model (deadband, resolution, backlash; config/profiles/realistic.yaml). Feedback
    # brings the head's swing well below off's within a few seconds of learning (6.7x over
    # this 12 s run's steady cycles; the learning goes on after it: docs/robot_path.md).
    out = tmp_path / 'res'
    rc = cli.main(['--compare', '--correction', 'feedback', '--pipeline', '--profile',
                   'realistic', '--duration-s', '12', '--no-camera', '--no-bag', '--no-video',
                   '--scene', 'flat', '--out', str(out), '--quiet'])
    assert rc == 0
    run = json.loads((out / 'corrected' / 'report.json').read_text())
    info = run['params']['run']
    assert info['pipeline'] is True and info['command_rate_hz'] == 50.0
    assert run['params']['sim']['imu_orientation'] == 'absent'
    summary = json.loads((out / 'compare' / 'report.json').read_text())
    assert summary['table']['head_yaw_rate_deg_s.peak']['ratio'] > 5.0


@pytest.mark.parametrize('args, text', [
    (['--duration-s', '-3'], 'positive'),
    (['--omega', 'fast'], 'not a number'),
    (['--scene', 'moon'], "objects = 'moon'"),
    (['--alpha-deg', '120'], 'alpha'),
    (['--camera-size-px', 'big'], 'WxH'),
    (['--compare', '--correction', 'off'], 'compare'),
    (['--ground', 'ice'], 'invalid choice'),
    (['--profile', 'moon'], "--profile 'moon'"),
])
def test_bad_arguments_get_a_clear_message(args, text, capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        cli.main(args + ['--out', str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert text in err and 'Traceback' not in err


def test_console_script_reports_bad_arguments_without_a_traceback():
    root = pathlib.Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root))
    proc = subprocess.run([sys.executable, '-m', 'snake_sim.cli.sim', '--duration-s', 'x'],
                          capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 2
    assert 'Traceback' not in proc.stderr and '--duration-s' in proc.stderr
