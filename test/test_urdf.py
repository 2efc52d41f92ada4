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

"""The generated URDF: tree, joint names and axes, limits, visuals, sensor frames, CLI."""

import math
import sys
import xml.etree.ElementTree as ET

import pytest

from snake_common.joints import joint_names
from snake_description import cli as urdf_cli
from snake_description import urdf


def parse(text):
    root = ET.fromstring(text)
    links = {e.get('name'): e for e in root.findall('link')}
    joints = {e.get('name'): e for e in root.findall('joint')}
    return root, links, joints


@pytest.mark.parametrize('n', [2, 9, 12])
def test_tree_names_axes_and_limits(n):
    _root, links, joints = parse(urdf.build_urdf(n_segments=n))
    movable = [name for name, j in joints.items() if j.get('type') == 'revolute']
    assert sorted(movable) == sorted(joint_names(n))
    # One root: base_link (the head); every other link has exactly one parent joint.
    children = [j.find('child').get('link') for j in joints.values()]
    assert len(children) == len(set(children))
    assert set(links) - set(children) == {'base_link'}
    for k in range(1, n):
        yaw, pitch = joints[f'joint_{k}_yaw'], joints[f'joint_{k}_pitch']
        assert yaw.find('axis').get('xyz') == '0 0 -1'
        assert pitch.find('axis').get('xyz') == '0 -1 0'
        assert yaw.find('parent').get('link') == urdf.segment_link(k)
        assert pitch.find('child').get('link') == urdf.segment_link(k + 1)
        lim = yaw.find('limit')
        assert float(lim.get('lower')) == pytest.approx(-math.pi / 2, abs=1e-5)
        assert float(lim.get('upper')) == pytest.approx(math.pi / 2, abs=1e-5)
        assert float(lim.get('velocity')) == 6.0
    for k in range(1, n + 1):
        link = links[urdf.segment_link(k)]
        assert link.find('visual/geometry/box') is not None      # RViz shows the snake
        assert float(link.find('inertial/mass').get('value')) == pytest.approx(0.2)


def test_joint_spacing_makes_the_body_about_a_metre_long():
    _root, _links, joints = parse(urdf.build_urdf(n_segments=9))
    xs = [float(j.find('origin').get('xyz').split()[0]) for j in joints.values()
          if j.get('type') == 'revolute']
    # Head centre to the last joint: 7.5 spacings; the tail's centre is half a spacing
    # further, so head to tail centre is 8 spacings and the body 9 x 0.11 = 0.99 m.
    assert -sum(xs) == pytest.approx(7.5 * 0.11)


def test_sensor_frames_for_ros_and_not_for_pybullet():
    _root, links, joints = parse(urdf.build_urdf())
    for frame in ('head_imu_link', 'head_camera_link', 'head_camera_optical_frame'):
        assert frame in links
    optical = joints['head_camera_optical_joint'].find('origin').get('rpy').split()
    assert [float(v) for v in optical] == pytest.approx([-math.pi / 2, 0, -math.pi / 2],
                                                        abs=1e-5)
    _root, links, _joints = parse(urdf.build_urdf(sensor_frames=False))
    assert 'head_camera_link' not in links


def test_the_body_is_stated_once_for_the_urdf_the_sim_and_the_nodes():
    # build_urdf's defaults, the simulation's fields and the nodes' n_segments are
    # snake_common.body.BodyGeometry's: the same default, unit and range everywhere.
    import dataclasses
    import inspect
    from snake_common.body import BodyGeometry
    from snake_driver.node_settings import DriverSettings
    from snake_gait.params import GaitParams
    from snake_sim.physics.params import SimParams
    defaults = inspect.signature(urdf.build_urdf).parameters
    body = {f.name: f for f in dataclasses.fields(BodyGeometry)}
    sim = {f.name: f for f in dataclasses.fields(SimParams)}
    for name, f in body.items():
        assert defaults[name].default == f.default, name
        assert sim[name].default == f.default and sim[name].metadata == f.metadata, name
    for cls in (GaitParams, DriverSettings):
        (n,) = [f for f in dataclasses.fields(cls) if f.name == 'n_segments']
        assert n.default == body['n_segments'].default
        assert n.metadata == body['n_segments'].metadata
    with pytest.raises(ValueError, match='servo_max_speed_rad_s'):
        urdf.build_urdf(servo_max_speed_rad_s=0.0)


def test_bad_arguments_name_the_field():
    with pytest.raises(ValueError, match='n_segments'):
        urdf.build_urdf(n_segments=1)
    with pytest.raises(ValueError, match='segment_length_m'):
        urdf.build_urdf(spacing_m=0.05, segment_length_m=0.1)


def test_snake_urdf_prints_and_writes(tmp_path, capsys):
    assert urdf_cli.main(['--n-segments', '4']) == 0
    text = capsys.readouterr().out
    assert set(parse(text)[2]) >= set(joint_names(4))
    out = tmp_path / 'snake.urdf'
    assert urdf_cli.main(['--n-segments', '5', '--out', str(out)]) == 0
    assert set(parse(out.read_text())[2]) >= set(joint_names(5))
    with pytest.raises(SystemExit) as e:
        urdf_cli.main(['--n-segments', '1'])
    assert e.value.code == 2
    assert 'n_segments = 1' in capsys.readouterr().err


def test_urdf_module_needs_no_pybullet():
    # robot_state_publisher's launch file imports it where pybullet may be absent.
    assert 'pybullet' not in sys.modules or urdf.__dict__.get('pybullet') is None
    assert 'import pybullet' not in open(urdf.__file__).read()


@pytest.mark.parametrize('hardware', sorted(urdf.ROS2_CONTROL_HARDWARE))
def test_ros2_control_block_every_joint_with_the_urdf_limits(hardware):
    n = 9
    plain = urdf.build_urdf(n_segments=n)
    text = urdf.build_urdf(n_segments=n, joint_limit_rad=1.2, servo_max_speed_rad_s=5.0,
                           ros2_control=hardware,
                           ros2_control_topics=('/s/joint_commands', '/s/joint_states'))
    root, _links, joints = parse(text)
    # An added block: without it the URDF is the plain one.
    assert ET.tostring(ET.fromstring(plain).find('link')) == ET.tostring(root.find('link'))
    assert ET.fromstring(plain).find('ros2_control') is None
    (block,) = root.findall('ros2_control')
    assert block.get('type') == 'system' and block.get('name') == 'snake'
    plugin, topic_based = urdf.ROS2_CONTROL_HARDWARE[hardware]
    assert block.find('hardware/plugin').text == plugin
    params = {p.get('name'): p.text for p in block.findall('hardware/param')}
    if topic_based:
        assert params == {'joint_commands_topic': '/s/joint_commands',
                          'joint_states_topic': '/s/joint_states'}
    # Every movable joint, in the gait's order (controller_joints' default).
    assert [j.get('name') for j in block.findall('joint')] == joint_names(n)
    for j in block.findall('joint'):
        lim = joints[j.get('name')].find('limit')
        cmd = {c.get('name'): {p.get('name'): float(p.text) for p in c.findall('param')}
               for c in j.findall('command_interface')}
        assert cmd == {'position': {'min': float(lim.get('lower')),
                                    'max': float(lim.get('upper'))},
                       'velocity': {'min': -float(lim.get('velocity')),
                                    'max': float(lim.get('velocity'))}}
        assert cmd['position']['max'] == pytest.approx(1.2)
        assert cmd['velocity']['max'] == 5.0
        states = [s.get('name') for s in j.findall('state_interface')]
        assert states == ['position', 'velocity']


def test_ros2_control_unknown_hardware_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="'gazebo' is not a known hardware .*mock"):
        urdf.build_urdf(ros2_control='gazebo')


def test_cli_ros2_control_block_with_the_namespace_topics(capsys):
    assert urdf_cli.main(['--ros2-control', 'topic', '--namespace', 'snake2']) == 0
    root = ET.fromstring(capsys.readouterr().out)
    params = {p.get('name'): p.text for p in root.findall('ros2_control/hardware/param')}
    assert params == {'joint_commands_topic': '/snake2/joint_commands',
                      'joint_states_topic': '/snake2/joint_states'}
    with pytest.raises(SystemExit) as e:
        urdf_cli.main(['--ros2-control', 'gazebo'])
    assert e.value.code == 2
    assert 'invalid choice' in capsys.readouterr().err
