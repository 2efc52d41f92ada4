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

"""Calibration files, the joint-command rules, the speed limiter and the watchdog (pure)."""

import math
import pathlib

from hypothesis import given, strategies as st
import pytest
from snake_common.joints import joint_names
from snake_driver.calibration import (CalibrationError, check_fits_protocol,
                                      default_calibration_path, JointCalibration,
                                      load_calibration, parse_calibration)
from snake_driver.commands import RateMeter, step_limit
from snake_driver.protocols import make_protocol
from snake_gait.commands import JointCommandRejected, parse_joint_targets

ROOT = pathlib.Path(__file__).resolve().parents[1]
SEED = ROOT / 'config' / 'calibration' / 'seed_robot.yaml'
NAMES = joint_names(9)


def _base():
    return {'defaults': {'neutral_us': 1500.0, 'us_per_rad': 572.958, 'min_us': 600.0,
                         'max_us': 2400.0},
            'joints': {n: {'channel': i} for i, n in enumerate(NAMES)}}


def test_seed_robot_calibration():
    cal = load_calibration(SEED, NAMES)
    assert cal.names == NAMES
    # Yaw servos on channels 0..7 head to tail, pitch on 8..15.
    assert cal.channels == list(range(16))
    j = cal.joints[0]
    assert (j.neutral_us, j.direction, j.min_us, j.max_us) == (1500.0, 1, 600.0, 2400.0)
    # About 10 us per degree.
    assert j.pulse_us(math.radians(10.0)) == pytest.approx(1600.0, abs=0.01)
    assert j.pulse_us(math.radians(-90.0)) == pytest.approx(600.0, abs=0.01)
    assert j.angle_limits_rad() == pytest.approx((-math.pi / 2, math.pi / 2), abs=1e-4)
    assert default_calibration_path().endswith('seed_robot.yaml')
    lsc = load_calibration(SEED.with_name('seed_robot_lsc16.yaml'), NAMES)
    assert lsc.channels == list(range(1, 17))
    for name in ('ssc32', 'maestro', 'lsc', 'lx16a'):
        p = make_protocol(name)
        check_fits_protocol(cal, p.channel_range, p.pulse_range_us, name)


@given(angle=st.floats(-10.0, 10.0, allow_nan=False))
def test_pulse_is_clamped_and_round_trips(angle):
    j = JointCalibration('joint_1_yaw', 0, 1450.0, -1, 600.0, 700.0, 2300.0, 6.0)
    p = j.pulse_us(angle)
    assert 700.0 <= p <= 2300.0
    lo, hi = j.angle_limits_rad()
    if lo <= angle <= hi:
        assert j.angle_rad(p) == pytest.approx(angle, abs=1e-9)
        assert p == pytest.approx(1450.0 - 600.0 * angle)


def test_pulses_at_plus_minus_90_form():
    data = _base()
    data['joints']['joint_2_yaw'] = {'channel': 1, 'pulse_at_plus_90_us': 650.0,
                                     'pulse_at_minus_90_us': 2450.0}
    j = parse_calibration(data, NAMES).joints[1]
    assert j.direction == -1
    assert j.us_per_rad == pytest.approx(1800.0 / math.pi)
    assert j.neutral_us == pytest.approx(1550.0)
    assert j.pulse_us(math.pi / 2) == pytest.approx(650.0)


@pytest.mark.parametrize('edit, words', [
    (lambda d: d['joints']['joint_1_yaw'].update(chanel=0),
     ['joints.joint_1_yaw.chanel', 'not a known key']),
    (lambda d: d['joints']['joint_2_yaw'].update(channel=0),
     ['joints.joint_2_yaw.channel = 0', 'joint_1_yaw', 'two joints on one channel']),
    (lambda d: d['joints']['joint_3_yaw'].update(min_us=2400.0, max_us=600.0),
     ['joints.joint_3_yaw', 'min_us = 2400', 'max_us = 600', 'inverted']),
    (lambda d: d['joints'].pop('joint_8_pitch'), ['joints.joint_8_pitch is missing']),
    (lambda d: d['joints'].update(joint_9_yaw={'channel': 20}),
     ['joints.joint_9_yaw', 'not a known key']),
    (lambda d: d['joints']['joint_1_pitch'].update(direction=0),
     ['joints.joint_1_pitch.direction = 0']),
    (lambda d: d['joints']['joint_1_pitch'].update(neutral_us=2500.0),
     ['joints.joint_1_pitch.neutral_us = 2500']),
    (lambda d: d['joints']['joint_4_yaw'].update(channel=-1),
     ['joints.joint_4_yaw.channel = -1']),
    (lambda d: d['joints']['joint_4_yaw'].pop('channel'), ['joints.joint_4_yaw.channel is '
                                                           'missing']),
    (lambda d: d['joints']['joint_4_yaw'].update(pulse_at_plus_90_us=600.0),
     ['joints.joint_4_yaw.pulse_at_minus_90_us is missing']),
    (lambda d: d['joints']['joint_4_yaw'].update(pulse_at_plus_90_us=600.0,
                                                 pulse_at_minus_90_us=2400.0,
                                                 us_per_rad=500.0),
     ['joints.joint_4_yaw.us_per_rad clashes']),
    (lambda d: d['defaults'].update(us_per_rad=float('nan')), ['us_per_rad = nan']),
    (lambda d: d.update(joint={}), ['calibration.joint', 'not a known key']),
])
def test_bad_calibration_names_the_key(edit, words):
    data = _base()
    edit(data)
    with pytest.raises(CalibrationError) as err:
        parse_calibration(data, NAMES, 'robot.yaml')
    msg = str(err.value)
    assert msg.startswith('robot.yaml: ')
    for w in words:
        assert w in msg


def test_bad_calibration_files(tmp_path):
    with pytest.raises(CalibrationError, match='cannot be read'):
        load_calibration(tmp_path / 'none.yaml', NAMES)
    bad = tmp_path / 'bad.yaml'
    bad.write_text('joints: [unclosed\n')
    with pytest.raises(CalibrationError, match='not valid YAML'):
        load_calibration(bad, NAMES)
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')
    with pytest.raises(CalibrationError, match='empty'):
        load_calibration(empty, NAMES)


def test_calibration_must_fit_the_protocol():
    data = _base()
    data['joints']['joint_1_yaw']['channel'] = 24
    cal = parse_calibration(data, NAMES, 'robot.yaml')
    with pytest.raises(CalibrationError, match=r'joint_1_yaw.channel = 24 .* maestro has '
                                               r'channels 0 \.\. 23'):
        check_fits_protocol(cal, (0, 23), (64.0, 4095.75), 'maestro')
    data = _base()
    data['defaults']['max_us'] = 2600.0
    cal = parse_calibration(data, NAMES, 'robot.yaml')
    with pytest.raises(CalibrationError, match=r'max_us = 2600 .* ssc32 takes pulses in '
                                               r'\[500, 2500\]'):
        check_fits_protocol(cal, (0, 31), (500.0, 2500.0), 'ssc32')


# ------------------------------------------------------------------ joint commands

INDEX = {n: i for i, n in enumerate(NAMES)}


def test_command_subset_in_any_order_maps_by_name():
    t = parse_joint_targets(['joint_3_pitch', 'joint_1_yaw'], [0.2, -0.1], [], INDEX)
    got = dict(zip(t.keys, t.positions))
    assert got == {INDEX['joint_3_pitch']: 0.2, 0: -0.1}


@pytest.mark.parametrize('names, pos, vel, words', [
    (['joint_1_yaw', 'joint_2_yaw'], [0.1], [], '2 names but 1 positions'),
    (['joint_1_yaw'], [0.1], [0.0, 0.0], '1 names but 2 velocities'),
    (['joint_1_yaw', 'tail'], [0.1, 0.2], [], "unknown joint names 'tail'"),
    (['joint_1_yaw', 'joint_1_yaw'], [0.1, 0.2], [], 'more than once: joint_1_yaw'),
    (['joint_1_yaw'], [float('nan')], [], 'position of joint_1_yaw is nan'),
    (['joint_1_yaw'], [float('inf')], [], 'position of joint_1_yaw is inf'),
    (['joint_1_yaw'], [0.1], [float('-inf')], 'velocity of joint_1_yaw is -inf'),
    ([], [], [], 'no joint names'),
])
def test_bad_commands_are_rejected_whole(names, pos, vel, words):
    with pytest.raises(JointCommandRejected, match=words):
        parse_joint_targets(names, pos, vel, INDEX)


@given(prev=st.lists(st.floats(500, 2500), min_size=1, max_size=8),
       data=st.data())
def test_step_limit_never_exceeds_the_step(prev, data):
    n = len(prev)
    tgt = data.draw(st.lists(st.floats(500, 2500), min_size=n, max_size=n))
    step = data.draw(st.lists(st.floats(0.0, 300.0), min_size=n, max_size=n))
    out = step_limit(prev, tgt, step)
    for p, t, s, o in zip(prev, tgt, step, out):
        assert abs(o - p) <= s + 1e-9
        assert min(p, t) - 1e-9 <= o <= max(p, t) + 1e-9
        if abs(t - p) <= s:
            assert o == t
    assert step_limit([None], [1234.0], [1.0]) == [1234.0]


def test_rate_meter():
    r = RateMeter()
    for k in range(50):
        r.tick(0.01 * k)
    assert r.rate_hz == pytest.approx(100.0, rel=1e-6)
