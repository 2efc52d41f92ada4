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
Checks of launch/*.launch.py and rviz/snake.rviz.

Two levels: (1) everywhere, the launch files are parsed as Python (ast) and their declared
arguments, defaults, nodes and LaunchConfiguration references are checked, and the small
helper functions they define are run; (2) where `launch` and `launch_ros` are importable
(a ROS 2 machine), each file is imported and generate_launch_description() is inspected.
"""

import ast
import importlib.util
import pathlib

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAUNCH_DIR = ROOT / 'launch'
RVIZ = ROOT / 'rviz' / 'snake.rviz'

# The arguments the issue lists, each in the launch file(s) where it means something, plus
# the node switches the replay recipes use (docs/rosbag.md).
COMMON = {'namespace', 'params_file', 'use_sim_time', 'joy_config', 'rviz', 'log_level',
          'teleop', 'joy', 'gait_node', 'seek', 'joy_dev', 'config_filepath', 'ros2_control',
          'ros2_control_hardware', 'ros2_control_stream', 'controllers_file'}
EXPECTED_ARGUMENTS = {
    'sim.launch.py': COMMON | {'gui', 'sim_clock', 'scene'},
    'robot.launch.py': COMMON | {'port', 'protocol', 'baud', 'calibration_file'},
}
ISSUE_ARGUMENTS = {'namespace', 'params_file', 'use_sim_time', 'gui', 'port', 'protocol',
                   'joy_config', 'rviz', 'log_level'}
LITERAL_DEFAULTS = {
    'sim.launch.py': {'namespace': 'snake', 'gui': 'false',
                      'joy_config': 'game_controller', 'rviz': 'true', 'log_level': 'info',
                      'teleop': 'true', 'joy': 'true', 'gait_node': 'true', 'seek': 'false',
                      'joy_dev': '0', 'config_filepath': '', 'ros2_control': 'false',
                      'ros2_control_hardware': 'topic', 'ros2_control_stream': 'trajectory'},
    'robot.launch.py': {'namespace': 'snake', 'use_sim_time': 'false', 'port': '/dev/ttyUSB0',
                        'protocol': 'ssc32', 'baud': '', 'calibration_file': '',
                        'joy_config': 'game_controller', 'rviz': 'false',
                        'log_level': 'info', 'teleop': 'true', 'joy': 'true',
                        'gait_node': 'true', 'seek': 'false', 'joy_dev': '0',
                        'config_filepath': '', 'ros2_control': 'false',
                        'ros2_control_hardware': 'topic', 'ros2_control_stream': 'trajectory'},
}
EXPECTED_EXECUTABLES = {
    'sim.launch.py': {'sim_node', 'gait_node', 'teleop_node', 'target_node', 'seek_node'},
    'robot.launch.py': {'driver_node', 'gait_node', 'teleop_node', 'target_node', 'seek_node'},
}
LAUNCH_FILES = sorted(EXPECTED_ARGUMENTS)


def _call_name(node):
    func = node.func
    return func.id if isinstance(func, ast.Name) else getattr(func, 'attr', None)


def _calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and _call_name(n) == name]


def _kwarg(call, name):
    for kw in call.keywords:
        if kw.arg == name:
            return kw.value
    return None


SUPPORT = ROOT / 'snake_description' / 'launch_support.py'
# What a launch file takes from snake_description.launch_support when it calls these.
SHARED = ('common_arguments', 'command_chain', 'description_nodes', 'driver_actions',
          'seek_nodes', 'ros2_control_arguments', 'ros2_control_nodes')


def _sources(path):
    """Return [(tree, text)] of the launch file and, if it uses them, the shared helpers."""
    text = path.read_text()
    tree = ast.parse(text, str(path))
    out = [(tree, text)]
    used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    if used & set(SHARED):
        support = SUPPORT.read_text()
        out.append((ast.parse(support, str(SUPPORT)), support))
    return out


def _declared(path):
    """Return (sources, {argument name: (default ast node, description, choices, text)})."""
    sources = _sources(path)
    out = {}
    for tree, text in sources:
        for call in _calls(tree, 'DeclareLaunchArgument'):
            name = call.args[0] if call.args else _kwarg(call, 'name')
            assert isinstance(name, ast.Constant), f'{path.name}: argument names must be literal'
            assert name.value not in out, f'{path.name}: {name.value} declared twice'
            description = _kwarg(call, 'description')
            choices = _kwarg(call, 'choices')
            out[name.value] = (
                _kwarg(call, 'default_value'),
                description.value if isinstance(description, ast.Constant) else None,
                ast.literal_eval(choices) if choices is not None else None, text)
    return sources, out


@pytest.mark.parametrize('filename', LAUNCH_FILES)
def test_launch_file_declares_the_arguments_each_documented(filename):
    path = LAUNCH_DIR / filename
    _sources_, declared = _declared(path)
    assert set(declared) == EXPECTED_ARGUMENTS[filename]
    for name, (default, description, choices, _text) in declared.items():
        assert description and len(description) > 20, f'{filename}: {name} is undocumented'
        assert default is not None, f'{filename}: {name} has no default'
        expected = LITERAL_DEFAULTS[filename].get(name)
        if expected is not None:
            assert isinstance(default, ast.Constant) and default.value == expected, (
                f'{filename}: {name} default must be {expected!r}')
            if choices is not None:
                assert expected in choices
    params_default = ast.get_source_segment(declared['params_file'][3], declared['params_file'][0])
    assert "'config'" in params_default and "'snake.yaml'" in params_default


def test_every_argument_of_the_issue_is_declared_somewhere():
    declared = set()
    for filename in LAUNCH_FILES:
        declared |= set(_declared(LAUNCH_DIR / filename)[1])
    assert ISSUE_ARGUMENTS <= declared


@pytest.mark.parametrize('filename', LAUNCH_FILES)
def test_launch_file_runs_the_nodes_and_uses_only_declared_arguments(filename):
    sources, declared = _declared(LAUNCH_DIR / filename)
    tree = sources[0][0]
    # driver_node is a LifecycleNode (robot.launch.py configures and activates it).
    # Nodes of a shared helper count only where the launch file calls it.
    used_helpers = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    unused = [f for t, _ in sources[1:] for f in ast.walk(t)
              if isinstance(f, ast.FunctionDef) and f.name in SHARED
              and f.name not in used_helpers]
    skip = {id(c) for f in unused for c in ast.walk(f)}
    nodes = [n for t, _ in sources for kind in ('Node', 'LifecycleNode')
             for n in _calls(t, kind) if id(n) not in skip]
    packages = {_kwarg(n, 'package').id if isinstance(_kwarg(n, 'package'), ast.Name)
                else _kwarg(n, 'package').value for n in nodes}
    assert {'PACKAGE', 'joy', 'robot_state_publisher', 'rviz2'} <= packages
    ours = {_kwarg(n, 'executable').value for n in nodes
            if isinstance(_kwarg(n, 'package'), ast.Name)}
    assert ours == EXPECTED_EXECUTABLES[filename]
    assert any(isinstance(c, ast.Constant) and c.value == 'snake_robot'
               for a in ast.walk(tree) if isinstance(a, ast.Assign) for c in [a.value])
    # The shared pieces are really used: arguments, the command chain, the description.
    for name in SHARED:
        if name == 'driver_actions' and filename == 'sim.launch.py':
            continue
        assert _calls(tree, name) or any(
            isinstance(_kwarg(c, 'function'), ast.Name) and _kwarg(c, 'function').id == name
            for c in _calls(tree, 'OpaqueFunction')), f'{filename} does not use {name}'
    # Every node gets the log level; a typo in a LaunchConfiguration name is caught here.
    assert all(_kwarg(n, 'ros_arguments') is not None for n in nodes)
    used = {c.args[0].value for t, _ in sources for c in _calls(t, 'LaunchConfiguration')
            if id(c) not in skip}
    assert used <= set(declared), f'undeclared: {used - set(declared)}'
    assert _calls(tree, 'PushRosNamespace') and _calls(tree, 'SetParameter')


def test_every_joy_config_choice_has_a_teleop_file_and_the_shared_files_exist():
    for filename in LAUNCH_FILES:
        choices = _declared(LAUNCH_DIR / filename)[1]['joy_config'][2]
        for choice in choices:
            assert (ROOT / 'config' / 'teleop' / f'{choice}.yaml').is_file()
    assert (ROOT / 'config' / 'snake.yaml').is_file()
    assert RVIZ.is_file()


def test_ros2_control_hardware_choices_are_the_urdf_s_and_the_controllers_follow_n(tmp_path):
    from snake_description import launch_support as h
    from snake_description.urdf import ROS2_CONTROL_HARDWARE
    from snake_common.joints import joint_names
    for filename in LAUNCH_FILES:
        choices = _declared(LAUNCH_DIR / filename)[1]['ros2_control_hardware'][2]
        assert choices == sorted(ROS2_CONTROL_HARDWARE)
        # Each stream: its controllers in the controllers file, its gait_node file.
        streams = _declared(LAUNCH_DIR / filename)[1]['ros2_control_stream'][2]
        assert streams == sorted(h.ROS2_CONTROL_STREAMS)
    controllers = yaml.safe_load((ROOT / 'config' / 'ros2_controllers.yaml').read_text())
    declared = controllers['/**/controller_manager']['ros__parameters']
    for stream, names in h.ROS2_CONTROL_STREAMS.items():
        assert all(n in declared for n in names), (stream, names)
        gait = yaml.safe_load((ROOT / 'config' / f'ros2_control_{stream}.yaml').read_text())
        topics = gait['/**/gait_node']['ros__parameters']
        assert topics[('trajectory' if stream == 'trajectory' else 'forward_command') +
                      '_topic'].split('/')[0] == names[0]
    shipped = ROOT / 'config' / 'ros2_controllers.yaml'
    # 9 segments: the file as shipped, whose lists are the gait's 16 joints.
    assert h.controllers_for(str(shipped), 9) == str(shipped)
    data = yaml.safe_load(shipped.read_text())
    lists = [s['ros__parameters']['joints'] for s in data.values()
             if 'joints' in s['ros__parameters']]
    assert len(lists) == 4 and all(j == joint_names(9) for j in lists)
    # 5 segments: a copy with 8 joints in every list, the rest unchanged.
    other = yaml.safe_load(open(h.controllers_for(str(shipped), 5)).read())
    for key, section in data.items():
        params = dict(section['ros__parameters'])
        if 'joints' in params:
            params['joints'] = joint_names(5)
        assert other[key]['ros__parameters'] == params


def test_launch_helpers_read_n_segments_and_rewrite_the_rviz_namespace(tmp_path):
    from snake_description import launch_support as h
    assert h.n_segments_from(str(ROOT / 'config' / 'snake.yaml')) == 9
    other = tmp_path / 'p.yaml'
    other.write_text('/**:\n  ros__parameters:\n    n_segments: 5\n')
    assert h.n_segments_from(str(other)) == 5
    other.write_text('/**/gait_node:\n  ros__parameters:\n    rate_hz: 50.0\n')
    assert h.n_segments_from(str(other)) == 9
    assert h.rviz_config_for(str(RVIZ), 'snake') == str(RVIZ)
    moved = pathlib.Path(h.rviz_config_for(str(RVIZ), '/robot2'))
    try:
        text = moved.read_text()
        assert '/robot2/odom' in text and '/robot2/head_camera/image_raw' in text
        assert '/snake/' not in text
    finally:
        moved.unlink()


def test_the_scene_is_the_last_parameter_file_s_that_sets_it(tmp_path):
    from snake_description.launch_support import scene_from
    sim, seek = str(ROOT / 'config' / 'sim.yaml'), str(ROOT / 'config' / 'seek.yaml')
    # config/sim.yaml keeps sim_node's default scene (cubes): none of these files sets one,
    # and the launch file then falls back to SimNodeSettings' default.
    assert scene_from([sim, sim, str(ROOT / 'config' / 'snake.yaml')]) is None
    assert scene_from([sim, seek]) == 'seek'
    mine = tmp_path / 'mine.yaml'
    mine.write_text('/snake/sim_node:\n  ros__parameters:\n    scene: cans,step\n'
                    '/**/gait_node:\n  ros__parameters:\n    scene: nope\n')
    assert scene_from([sim, seek, str(mine)]) == 'cans,step'
    assert scene_from([str(ROOT / 'config' / 'snake.yaml')]) is None


def test_teleop_takes_the_pad_file_first_and_params_file_last():
    # ROS applies parameter files in order: the last one wins. The user's params_file must
    # beat the packaged pad mapping (a custom mapping in it was silently overridden).
    tree = ast.parse(SUPPORT.read_text())
    teleop = next(n for n in _calls(tree, 'Node')
                  if getattr(_kwarg(n, 'executable'), 'value', None) == 'teleop_node')
    params = _kwarg(teleop, 'parameters')
    assert [e.id for e in params.elts] == ['pad_file', 'params_file']
    joy = next(n for n in _calls(tree, 'Node')
               if getattr(_kwarg(n, 'package'), 'value', None) == 'joy')
    assert 'joy_dev' in ast.unparse(_kwarg(joy, 'parameters'))


def test_rviz_config_shows_the_snake_in_the_odom_frame():
    config = yaml.safe_load(RVIZ.read_text())
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'odom'
    displays = {d['Class'].split('/')[-1]: d for d in manager['Displays']}
    assert {'RobotModel', 'TF', 'Odometry', 'Image'} <= set(displays)
    model = displays['RobotModel']
    assert model['Description Source'] == 'Topic'
    assert model['Description Topic']['Value'] == '/snake/robot_description'
    assert model['Description Topic']['Durability Policy'] == 'Transient Local'
    assert displays['Odometry']['Topic']['Value'] == '/snake/odom'
    assert displays['Image']['Topic']['Value'] == '/snake/head_camera/image_raw'
    # Sensor streams come with qos_profile_sensor_data: a best-effort reader matches both.
    assert displays['Image']['Topic']['Reliability Policy'] == 'Best Effort'
    assert all(d['Enabled'] for d in displays.values())


# -- with launch installed (a ROS 2 machine) ------------------------------------------------

def _have_launch():
    return (importlib.util.find_spec('launch') is not None
            and importlib.util.find_spec('launch_ros') is not None)


needs_launch = pytest.mark.skipif(
    not _have_launch(),
    reason='launch and launch_ros are not importable here (they come with a ROS 2 Jazzy '
           'install, not from PyPI); the ast checks above still run')


def _import(filename):
    spec = importlib.util.spec_from_file_location(filename.replace('.', '_'),
                                                  LAUNCH_DIR / filename)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@needs_launch
@pytest.mark.parametrize('filename', LAUNCH_FILES)
def test_generate_launch_description_declares_documented_arguments(filename):
    from launch import LaunchContext
    from launch.utilities import perform_substitutions

    description = _import(filename).generate_launch_description()
    arguments = {a.name: a for a in description.get_launch_arguments()}
    assert set(arguments) == EXPECTED_ARGUMENTS[filename]
    context = LaunchContext()
    if filename == 'sim.launch.py':
        # /clock, but the system clock with ros2_control (docs/ros2_control.md).
        context.launch_configurations['ros2_control'] = 'true'
        assert perform_substitutions(context, arguments['use_sim_time'].default_value) == \
            'false'
        context.launch_configurations['ros2_control'] = 'false'
        assert perform_substitutions(context, arguments['use_sim_time'].default_value) == \
            'true'
    context.launch_configurations['use_sim_time'] = (
        'true' if filename == 'sim.launch.py' else LITERAL_DEFAULTS[filename]['use_sim_time'])
    for name, argument in arguments.items():
        assert argument.description and len(argument.description) > 20, name
        expected = LITERAL_DEFAULTS[filename].get(name)
        if expected is not None:
            assert perform_substitutions(context, argument.default_value) == expected, name
    params = ' '.join(s.describe() for s in arguments['params_file'].default_value)
    assert 'snake.yaml' in params
    if filename == 'sim.launch.py':
        assert perform_substitutions(context, arguments['sim_clock'].default_value) == 'true'
