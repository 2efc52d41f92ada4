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
What sim.launch.py and robot.launch.py share: arguments, the command chain, description, RViz.

n_segments_from, scene_from and rviz_config_for are pure; the others import launch and
launch_ros when they are called (inside a launch), so this module imports anywhere.
"""

import os
import tempfile

from snake_common.joints import DEFAULT_N_SEGMENTS
import yaml

PACKAGE = 'snake_robot'
# The namespace written in rviz/snake.rviz; rewritten when `namespace` differs.
RVIZ_NAMESPACE = 'snake'


def n_segments_from(params_file):
    """Return n_segments from the `/**` section of params_file (DEFAULT_N_SEGMENTS if unset)."""
    with open(params_file) as f:
        data = yaml.safe_load(f) or {}
    for key in ('/**', '**'):
        value = (data.get(key) or {}).get('ros__parameters', {}).get('n_segments')
        if value is not None:
            return int(value)
    return DEFAULT_N_SEGMENTS


def _sections_for(data, node):
    # The ros__parameters of every section of a parameter file that applies to node.
    for key, section in (data or {}).items():
        name = str(key).strip('/')
        if name in ('**', node) or name.endswith('/' + node):
            yield (section or {}).get('ros__parameters') or {}


def scene_from(params_files, node='sim_node'):
    """
    Return the scene the parameter files give node (the last file that sets it wins).

    params_files: paths in the order the launch file passes them. Returns None when none
    sets it.
    """
    scene = None
    for path in params_files:
        with open(path) as f:
            for params in _sections_for(yaml.safe_load(f), node):
                if 'scene' in params:
                    scene = str(params['scene'])
    return scene


def scene_default(files, fallback):
    """
    Return a substitution: the scene the parameter files give sim_node (scene_from).

    files: the paths (substitutions) sim.launch.py passes sim_node, in order; the default
    of its `scene` argument, so that scene:=... overrides them and its absence changes
    nothing. fallback: the scene when none of them sets one (sim_node's own default).
    """
    from launch.substitution import Substitution
    from launch.utilities import normalize_to_list_of_substitutions, perform_substitutions

    class _FilesScene(Substitution):
        def describe(self):
            return "the scene of the parameter files (config/sim.yaml's, seek.yaml's with " \
                   "seek:=true, params_file's if it sets one)"

        def perform(self, context):
            paths = [perform_substitutions(context, normalize_to_list_of_substitutions(f))
                     for f in files]
            scene = scene_from(paths)
            return fallback if scene is None else scene

    return _FilesScene()


def rviz_config_for(path, namespace):
    """Return an RViz config path whose topics are under namespace (a temp copy if needed)."""
    namespace = namespace.strip('/')
    if namespace == RVIZ_NAMESPACE:
        return path
    with open(path) as f:
        text = f.read()
    prefix = f'/{namespace}/' if namespace else '/'
    text = text.replace(f'/{RVIZ_NAMESPACE}/', prefix)
    fd, out = tempfile.mkstemp(prefix='snake_', suffix='.rviz')
    with os.fdopen(fd, 'w') as f:
        f.write(text)
    return out


def description_nodes(context, fixed_frame=None):
    """
    Return robot_state_publisher with the generated URDF, and RViz if asked for.

    For an OpaqueFunction: reads the launch arguments params_file, log_level, rviz and
    namespace. fixed_frame overrides the RViz config's (robot.launch.py: base_link, the real
    robot has no odom).
    """
    from launch.conditions import IfCondition
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
    from launch_ros.actions import Node
    from launch_ros.parameter_descriptions import ParameterValue
    from launch_ros.substitutions import FindPackageShare
    from snake_description.urdf import build_urdf

    params_file = LaunchConfiguration('params_file').perform(context)
    urdf = build_urdf(n_segments=n_segments_from(params_file), **_ros2_control_urdf(context))
    log_level = LaunchConfiguration('log_level').perform(context)
    actions = [Node(
        package='robot_state_publisher', executable='robot_state_publisher',
        name='robot_state_publisher', output='screen',
        parameters=[{'robot_description': ParameterValue(urdf, value_type=str)}],
        ros_arguments=['--log-level', log_level])]
    if IfCondition(LaunchConfiguration('rviz')).evaluate(context):
        saved = PathJoinSubstitution(
            [FindPackageShare(PACKAGE), 'rviz', 'snake.rviz']).perform(context)
        config = rviz_config_for(saved, LaunchConfiguration('namespace').perform(context))
        arguments = ['-d', config]
        if fixed_frame:
            arguments += ['--fixed-frame', fixed_frame]
        actions.append(Node(
            package='rviz2', executable='rviz2', name='rviz2', output='screen',
            arguments=arguments, ros_arguments=['--log-level', log_level]))
    return actions


def _ros2_control_urdf(context):
    # build_urdf's ros2_control arguments for the launch arguments (none without them).
    from launch.substitutions import LaunchConfiguration
    if LaunchConfiguration('ros2_control').perform(context) != 'true':
        return {}
    from snake_description.cli import ros2_control_topics
    return {'ros2_control': LaunchConfiguration('ros2_control_hardware').perform(context),
            'ros2_control_topics': ros2_control_topics(
                LaunchConfiguration('namespace').perform(context))}


def common_arguments():
    """
    Return the DeclareLaunchArgument actions both launch files take, each documented.

    namespace, params_file, joy_config, joy_dev, config_filepath, log_level, and the
    teleop / joy / gait_node switches of the replay recipes (docs/rosbag.md). use_sim_time
    and rviz differ per file and are declared there.
    """
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import PathJoinSubstitution
    from launch_ros.substitutions import FindPackageShare
    return [
        DeclareLaunchArgument(
            'namespace', default_value='snake',
            description='ROS namespace of every node and topic of this snake (relative '
                        'topics: /<namespace>/joint_commands, ...); empty for none'),
        DeclareLaunchArgument(
            'params_file',
            default_value=PathJoinSubstitution([FindPackageShare(PACKAGE), 'config',
                                                'snake.yaml']),
            description='ROS parameter file given to every snake_robot node (n_segments in '
                        'its /** section also sizes the URDF)'),
        DeclareLaunchArgument(
            'joy_config', default_value='game_controller',
            choices=['game_controller', 'xbox', 'ps4'],
            description='teleop mapping config/teleop/<joy_config>.yaml; game_controller '
                        'runs joy game_controller_node (Xbox, PS4, PS5 alike), xbox and ps4 '
                        'run joy joy_node with the raw layout of that pad'),
        DeclareLaunchArgument(
            'joy_dev', default_value='0',
            description='joystick device index of the joy node (its device_id: 0 is '
                        '/dev/input/js0 for joy_node, the first SDL pad for '
                        'game_controller_node), as teleop_twist_joy takes it'),
        DeclareLaunchArgument(
            'config_filepath', default_value='',
            description="teleop_node's pad mapping file (your own pad, as teleop_twist_joy's "
                        'argument of that name); empty = the packaged '
                        'config/teleop/<joy_config>.yaml. params_file is applied after it'),
        DeclareLaunchArgument(
            'log_level', default_value='info',
            choices=['debug', 'info', 'warn', 'error', 'fatal'],
            description='log level of every node (--ros-args --log-level)'),
        DeclareLaunchArgument(
            'teleop', default_value='true', choices=['true', 'false'],
            description='true: run teleop_node (Joy -> gait/command); false when gait/command '
                        'comes from elsewhere, e.g. a bag'),
        DeclareLaunchArgument(
            'joy', default_value='true', choices=['true', 'false'],
            description='true: run the joy node for the pad; false when joy comes from a bag'),
        DeclareLaunchArgument(
            'gait_node', default_value='true', choices=['true', 'false'],
            description='true: run gait_node (gait/command -> joint_commands); false when '
                        'joint_commands comes from a bag'),
        DeclareLaunchArgument(
            'seek', default_value='false', choices=['true', 'false'],
            description='true: also run target_node and seek_node (go to the red can, '
                        'docs/seek.md) with config/seek.yaml; the seek starts disabled '
                        "(service seek/enable) and the pad's deadman takes over"),
    ]


def driver_actions(context):
    """
    Return driver_node as a lifecycle node that configures and activates itself.

    For an OpaqueFunction inside the namespaced group of robot.launch.py: reads the launch
    arguments params_file, port, protocol, baud, calibration_file and log_level. Parameters
    in order: config/driver.yaml, params_file, then the arguments (baud only when given).
    The node starts with autostart true: it runs configure and then activate itself, so no
    transition depends on a service call from the launch process. Driven from here (launch_ros'
    ChangeState events, as this file once did), a response or a transition_event that Fast
    DDS drops before it has matched the launch's endpoints leaves the driver inactive for
    good (ros2/rcl#1166; a CI run with 16 processes on 2 cores saw it). A bad calibration
    still ends the node with one line, and `ros2 lifecycle set` works as before.
    """
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
    from launch_ros.actions import LifecycleNode
    from launch_ros.substitutions import FindPackageShare

    overrides = {'port': LaunchConfiguration('port').perform(context),
                 'protocol': LaunchConfiguration('protocol').perform(context),
                 'calibration_file': LaunchConfiguration('calibration_file').perform(context),
                 'autostart': True}
    baud = LaunchConfiguration('baud').perform(context).strip()
    if baud:
        try:
            overrides['baud'] = int(baud)
        except ValueError:
            raise RuntimeError(f'baud:={baud!r} is not an integer (bit/s, e.g. 9600)') from None
    driver_yaml = PathJoinSubstitution(
        [FindPackageShare(PACKAGE), 'config', 'driver.yaml']).perform(context)
    return [LifecycleNode(
        package=PACKAGE, executable='driver_node', name='driver_node', namespace='',
        output='screen',
        parameters=[driver_yaml, LaunchConfiguration('params_file').perform(context),
                    overrides],
        ros_arguments=['--log-level', LaunchConfiguration('log_level').perform(context)])]


def command_chain():
    """
    Return gait_node, teleop_node and the joy node, each switchable by its launch argument.

    For a GroupAction that has pushed the namespace and set use_sim_time. teleop_node takes
    its pad mapping (config_filepath, or the packaged config/teleop/<joy_config>.yaml) first
    and params_file after it, so a user's mapping in params_file wins; the joy node gets
    joy_dev as its device_id.
    """
    from launch.conditions import IfCondition
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
    from launch.substitutions import PythonExpression
    from launch_ros.actions import Node
    from launch_ros.parameter_descriptions import ParameterValue
    from launch_ros.substitutions import FindPackageShare
    params_file = LaunchConfiguration('params_file')
    joy_config = LaunchConfiguration('joy_config')
    # Jazzy's PathJoinSubstitution takes no nested lists (a part made of substitutions):
    # the pad's file name is joined inside the expression instead.
    teleop_dir = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'teleop'])
    pad_file = PythonExpression(["'", LaunchConfiguration('config_filepath'), "' or '",
                                 teleop_dir, '/', joy_config, ".yaml'"])
    ros_log = ['--log-level', LaunchConfiguration('log_level')]
    joy_executable = PythonExpression(
        ["'game_controller_node' if '", joy_config, "' == 'game_controller' else 'joy_node'"])
    gait_params, gait_remaps = gait_ros2_control_parameters()
    return [
        Node(
            package=PACKAGE, executable='gait_node', name='gait_node', output='screen',
            parameters=gait_params, remappings=gait_remaps, ros_arguments=ros_log,
            condition=IfCondition(LaunchConfiguration('gait_node'))),
        Node(
            package=PACKAGE, executable='teleop_node', name='teleop_node', output='screen',
            parameters=[pad_file, params_file], ros_arguments=ros_log,
            condition=IfCondition(LaunchConfiguration('teleop'))),
        Node(
            package='joy', executable=joy_executable, output='screen',
            # joy repeats the pad state at 20 Hz, well inside teleop's joy_timeout_s; it is
            # a device driver, so it stays on wall time.
            parameters=[params_file, {
                'autorepeat_rate': 20.0, 'use_sim_time': False,
                'device_id': ParameterValue(LaunchConfiguration('joy_dev'), value_type=int)}],
            ros_arguments=ros_log,
            condition=IfCondition(LaunchConfiguration('joy'))),
    ]


def seek_nodes():
    """
    Return target_node and seek_node with config/seek.yaml, if the launch argument seek is true.

    For a GroupAction that has pushed the namespace and set use_sim_time. teleop_node keeps
    running: seek_node starts disabled, and any gait/command from teleop (its deadman held)
    disables it again, so the two never drive at once.
    """
    from launch.conditions import IfCondition
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
    from launch_ros.actions import Node
    from launch_ros.substitutions import FindPackageShare
    seek_yaml = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'seek.yaml'])
    # params_file last: a user's file can tune the seek.
    params = [seek_yaml, LaunchConfiguration('params_file')]
    ros_log = ['--log-level', LaunchConfiguration('log_level')]
    return [
        Node(package=PACKAGE, executable='target_node', name='target_node', output='screen',
             parameters=params, ros_arguments=ros_log,
             condition=IfCondition(LaunchConfiguration('seek'))),
        Node(package=PACKAGE, executable='seek_node', name='seek_node', output='screen',
             parameters=params, ros_arguments=ros_log,
             condition=IfCondition(LaunchConfiguration('seek'))),
    ]


# ros2_control_stream -> the controllers that carry the gait's stream (active together).
ROS2_CONTROL_STREAMS = {
    'trajectory': ('gait_trajectory_controller',),
    'forward': ('forward_position_controller', 'forward_velocity_controller'),
}


def ros2_control_arguments():
    """Return the DeclareLaunchArgument actions of the ros2_control mode (both launch files)."""
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import PathJoinSubstitution
    from launch_ros.substitutions import FindPackageShare
    return [
        DeclareLaunchArgument(
            'ros2_control', default_value='false', choices=['true', 'false'],
            description='true: the snake behind ros2_control (docs/ros2_control.md): the URDF '
                        'gets a <ros2_control> block, ros2_control_node and the spawners run, '
                        'gait_node feeds the controller of ros2_control_stream, and the '
                        'hardware talks to sim_node or driver_node on joint_commands and '
                        'joint_states'),
        DeclareLaunchArgument(
            'ros2_control_stream', default_value='trajectory',
            choices=['forward', 'trajectory'],   # ROS2_CONTROL_STREAMS (test_launch_files)
            description='ros2_control: how the gait reaches the hardware. trajectory '
                        '(the default): gait_trajectory_controller (a segment per gait '
                        "tick, sampled at every update: each update sends the gait's "
                        'target for its own time); forward: forward_position_controller and '
                        "forward_velocity_controller (each update sends the newest tick's "
                        'targets as they are, on average half an update late). The other '
                        'stays loaded, inactive (docs/ros2_control.md)'),
        DeclareLaunchArgument(
            'ros2_control_hardware', default_value='topic',
            # snake_description.urdf.ROS2_CONTROL_HARDWARE (test_launch_files checks it)
            choices=['joint_state_topic', 'mock', 'topic'],
            description='the <ros2_control> hardware: topic (topic_based_ros2_control/'
                        'TopicBasedSystem, the bench), joint_state_topic (joint_state_topic_'
                        'hardware_interface/JointStateTopicSystem, stock Jazzy), mock '
                        '(mock_components/GenericSystem: no robot follows)'),
        DeclareLaunchArgument(
            'controllers_file',
            default_value=PathJoinSubstitution([FindPackageShare(PACKAGE), 'config',
                                                'ros2_controllers.yaml']),
            description='ros2_control: the controllers YAML of controller_manager (and '
                        "gait_node's /**/gait_node section); its joint lists are rewritten "
                        'for the n_segments of params_file'),
    ]


def controllers_for(path, n_segments):
    """
    Return a controllers YAML whose joint lists are n_segments' joints (a temp copy if needed).

    Every `joints` list of a /**/<controller> section is set to snake_common.joints.joint_names
    (the gait's order); the file as given when it already is.
    """
    from snake_common.joints import joint_names
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    names = joint_names(n_segments)
    changed = False
    for section in data.values():
        params = (section or {}).get('ros__parameters', {}) if isinstance(section, dict) else {}
        if isinstance(params.get('joints'), list) and params['joints'] != names:
            params['joints'] = names
            changed = True
    if not changed:
        return path
    fd, out = tempfile.mkstemp(prefix='snake_controllers_', suffix='.yaml')
    with os.fdopen(fd, 'w') as f:
        yaml.safe_dump(data, f, sort_keys=False)
    return out


def ros2_control_nodes(context):
    """
    Return ros2_control_node and the spawners, if the launch argument ros2_control is true.

    For an OpaqueFunction inside the namespaced group: controller_manager reads the URDF on
    robot_description in its own namespace (the snake's, where robot_state_publisher
    publishes it) and the controllers file; joint_state_broadcaster and the gait's stream
    (ROS2_CONTROL_STREAMS[ros2_control_stream]) start active, the other stream and
    joint_trajectory_controller inactive (switch_controllers swaps them).
    """
    from launch.conditions import IfCondition
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node
    if not IfCondition(LaunchConfiguration('ros2_control')).evaluate(context):
        return []
    params_file = LaunchConfiguration('params_file').perform(context)
    controllers = controllers_for(LaunchConfiguration('controllers_file').perform(context),
                                  n_segments_from(params_file))
    ros_log = ['--log-level', LaunchConfiguration('log_level').perform(context)]
    namespace = '/' + LaunchConfiguration('namespace').perform(context).strip('/')
    namespace = '' if namespace == '/' else namespace

    stream = LaunchConfiguration('ros2_control_stream').perform(context)
    active = ROS2_CONTROL_STREAMS[stream]
    inactive = [c for k, cs in ROS2_CONTROL_STREAMS.items() if k != stream for c in cs]

    def spawner(*names):
        return Node(package='controller_manager', executable='spawner', output='screen',
                    arguments=[*names, '--controller-manager', 'controller_manager',
                               '--controller-manager-timeout', '60'],
                    ros_arguments=ros_log)
    return [
        Node(package='controller_manager', executable='ros2_control_node',
             name='controller_manager', output='screen', parameters=[controllers],
             # robot_state_publisher's, with the <ros2_control> block (absolute: explicit).
             remappings=[('robot_description', f'{namespace}/robot_description')],
             ros_arguments=ros_log),
        spawner('joint_state_broadcaster', *active, '--activate-as-group'),
        spawner(*inactive, 'joint_trajectory_controller', '--inactive'),
    ]


def gait_ros2_control_parameters():
    """
    Return gait_node's parameter files and remapping for the launch argument ros2_control.

    (params_file, then the controllers file's /**/gait_node section when ros2_control is true:
    controller_manager, then config/ros2_control_<ros2_control_stream>.yaml: the stream's
    topics), and joint_commands -> gait/joint_commands when true: the hardware publishes
    joint_commands then.
    """
    from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
    from launch.substitutions import PythonExpression
    from launch_ros.substitutions import FindPackageShare
    on = LaunchConfiguration('ros2_control')
    second = PythonExpression(["'", LaunchConfiguration('controllers_file'), "' if '", on,
                               "' == 'true' else '", LaunchConfiguration('params_file'), "'"])
    config_dir = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config'])
    third = PythonExpression(["'", config_dir, '/ros2_control_',
                              LaunchConfiguration('ros2_control_stream'), ".yaml' if '", on,
                              "' == 'true' else '", second, "'"])
    topic = PythonExpression(["'gait/joint_commands' if '", on,
                              "' == 'true' else 'joint_commands'"])
    return [LaunchConfiguration('params_file'), second, third], [('joint_commands', topic)]
