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

"""snake-replay end to end: report, plots, video and bag from a bag; one-line errors, exit 2."""

import json
import math
import os
import pathlib
import subprocess
import sys

import pytest

from snake_sim.cli import replay as replay_cli
from test_replay import gait_command_entries
from test_replay import header
from test_replay import joint_state
from test_replay import JOY
from test_replay import joy
from test_replay import JS
from test_replay import recorded_joint_commands
from test_replay import STORE
from test_replay import write_bag

pytestmark = pytest.mark.sim
ROOT = pathlib.Path(__file__).resolve().parents[1]
FAST_RAMP = ['--omega-accel-rad-s2', '10', '--alpha-rate-rad-s', '2']
FINITE = ('head_yaw_rate_deg_s.peak', 'head_yaw_rate_deg_s.rms', 'speed_m_s',
          'body_lengths_per_cycle', 'heading_drift_deg_per_cycle',
          'camera_shift_px_per_frame.rms', 'joint_tracking_error_deg.rms', 'real_time_factor')


def value(report, dotted):
    node = report
    for part in dotted.split('.'):
        node = node[part]
    return node


def test_gait_command_bag_end_to_end_writes_what_snake_sim_writes(tmp_path, capsys):
    entries = gait_command_entries('/snake/gait/command', seconds=6.0)
    entries.append(('/snake/gait/command', JS, 1.001, joint_state(['omega'], [math.nan])))
    entries += [('/snake/joy', JOY, k * 0.05, joy()) for k in range(20)]
    bag = write_bag(tmp_path / 'in', entries, 'mcap')
    out = tmp_path / 'out'
    rc = replay_cli.main([str(bag), '--camera-size-px', '48x36', '--camera-rate-hz', '10',
                          '--settle-cycles', '0.5', '--correction', 'kinematic', '--tail-s', '2',
                          '--out', str(out), '--quiet'] + FAST_RAMP)
    assert rc == 0
    report = json.loads((out / 'report.json').read_text())
    for key in FINITE:
        v = value(report, key)
        assert isinstance(v, float) and math.isfinite(v), key
    assert report['window']['cycles'] >= 1
    assert value(report, 'head_yaw_rate_deg_s.peak') < 60.0        # kinematic correction on
    assert report['speed_m_s'] > 0.3
    r = report['replay']
    assert (r['topic'], r['kind'], r['storage']) == ('/snake/gait/command', 'gait_command',
                                                     'mcap')
    assert r['other_inputs'] == [{'topic': '/snake/joy', 'kind': 'joy'}]
    assert r['messages']['in_topic'] == 121
    assert r['messages']['used'] == 120 and r['messages']['skipped'] == 1
    assert r['messages']['skipped_by_reason'] == {'non_finite': 1}
    assert r['messages']['watchdog_stops_s'] == [pytest.approx(6.45, abs=0.01)]
    assert r['duration_s'] == pytest.approx(7.95)
    assert report['params']['gait']['head_correction'] == 'kinematic'
    for f in ('head_yaw_rate.png', 'paths.png', 'head_camera.mp4'):
        assert (out / f).stat().st_size > 1000, f
    assert 'wrote' in capsys.readouterr().out
    from rosbags.rosbag2 import Reader
    with Reader(out / 'bag') as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts['/snake/joint_commands'] > 300            # about 50 Hz for 7.95 s


def test_joint_commands_bag_report_has_no_gait_and_says_so(tmp_path):
    bag = write_bag(tmp_path / 'in', recorded_joint_commands(seconds=3.0), 'sqlite3')
    out = tmp_path / 'out'
    assert replay_cli.main([str(bag), '--no-camera', '--no-bag', '--no-video', '--tail-s', '0.5',
                            '--out', str(out), '--quiet']) == 0
    report = json.loads((out / 'report.json').read_text())
    assert report['params']['gait'] is None
    assert report['replay']['kind'] == 'joint_commands'
    assert report['replay']['storage'] == 'sqlite3'
    assert 'no gait generator' in report['replay']['note']
    assert report['body_lengths_per_cycle'] is None
    assert report['head_yaw_rate_deg_s']['peak'] > 100.0
    assert report['speed_m_s'] > 0.1
    assert not (out / 'bag').exists()


def _bag_without_inputs(path):
    """Write a bag whose only topic is a TwistStamped: nothing snake-replay can play."""
    t = STORE.types
    zero = t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    msg = t['geometry_msgs/msg/TwistStamped'](
        header=header(), twist=t['geometry_msgs/msg/Twist'](linear=zero, angular=zero))
    return write_bag(path, [('/snake/cmd_vel_stamped', 'geometry_msgs/msg/TwistStamped', 0.0,
                             msg)])


@pytest.mark.parametrize('case, extra, text', [
    ('missing', [], 'no such file or directory'),
    ('folder', [], 'a folder without metadata.yaml is not a rosbag2'),
    ('no_inputs', [], 'no joy, gait/command or joint_commands topic to replay'),
    ('good', ['--topic', '/snake/nope'], 'topic /snake/nope is not in the bag'),
    ('good', ['--kind', 'joy'], 'no joy topic to replay'),
    ('joy', ['--joy-config', 'n64'], 'neither one of game_controller'),
    ('good', ['--start-offset-s', '-1'], 'start_offset_s = -1.0 is not allowed'),
])
def test_bad_bags_and_choices_exit_2_with_one_line(tmp_path, capsys, case, extra, text):
    path = tmp_path / 'bag'
    if case == 'folder':
        path.mkdir()
    elif case == 'garbage':
        path = tmp_path / 'bag.mcap'
        path.write_bytes(b'\x89MCAP0\r\n' + os.urandom(200))
    elif case == 'no_inputs':
        _bag_without_inputs(path)
    elif case == 'good':
        write_bag(path, gait_command_entries(seconds=0.5))
    elif case == 'joy':
        write_bag(path, [('/snake/joy', JOY, 0.0, joy())])
    rc = replay_cli.main([str(path), '--no-camera', '--out', str(tmp_path / 'out'), '--quiet']
                         + extra)
    err = capsys.readouterr().err
    assert rc == 2
    assert text in err, err
    assert err.count('\n') == 1 and err.startswith('snake-replay: error: ')
    assert not (tmp_path / 'out' / 'report.json').exists()


def test_console_script_reports_a_bad_bag_without_a_traceback(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    (tmp_path / 'x.db3').write_bytes(b'not a database at all')
    proc = subprocess.run([sys.executable, '-m', 'snake_sim.cli.replay', str(tmp_path / 'x.db3'),
                           '--out', str(tmp_path / 'out')],
                          capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 1   # a run-time failure (README)
    assert 'Traceback' not in proc.stderr
    assert 'snake-replay: error: ' in proc.stderr and 'x.db3' in proc.stderr
