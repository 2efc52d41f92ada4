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
The simulated snake: sim_node, gait_node, teleop_node, a joy node, robot_state_publisher, RViz.

    ros2 launch snake_robot sim.launch.py
    ros2 launch snake_robot sim.launch.py gui:=true joy_config:=ps4 rviz:=false
    ros2 launch snake_robot sim.launch.py seek:=true     # + target_node, seek_node, the can
    ros2 launch snake_robot sim.launch.py scene:=flat    # no objects (for measuring)
    ros2 launch snake_robot sim.launch.py --show-args

Every node runs under `namespace` and uses relative topics, so two snakes can run side by
side. sim_node gets config/sim.yaml, then params_file, then the gui / sim_clock / scene
arguments (scene, when not given, is what those files say). robot_description comes from
snake_description.urdf.build_urdf(n_segments), called in an OpaqueFunction with n_segments
read from params_file (no xacro, no external command); the arguments and nodes both launch
files share are in snake_description/launch_support.py. Replay recipes that switch nodes
off with teleop:=false, joy:=false, gait_node:=false: docs/rosbag.md.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.actions import GroupAction
from launch.actions import OpaqueFunction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch.substitutions import PythonExpression
from launch_ros.actions import Node
from launch_ros.actions import PushRosNamespace
from launch_ros.actions import SetParameter
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare
from snake_description.launch_support import command_chain, common_arguments, description_nodes
from snake_description.launch_support import ros2_control_arguments, ros2_control_nodes
from snake_description.launch_support import scene_default, seek_nodes
from snake_sim.physics.params import SimNodeSettings

PACKAGE = 'snake_robot'


def generate_launch_description():
    """Declare the arguments and the nodes of the simulated snake."""
    use_sim_time = LaunchConfiguration('use_sim_time')
    sim_yaml = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'sim.yaml'])
    # seek:=true: config/seek.yaml's sim_node section (the red can scene) after sim.yaml;
    # seek:=false: sim.yaml again, which changes nothing.
    scene_yaml = PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', PythonExpression(
        ["'seek.yaml' if '", LaunchConfiguration('seek'), "' == 'true' else 'sim.yaml'"])])
    arguments = common_arguments() + [
        DeclareLaunchArgument(
            # ros2_control's update loop is paced by the system clock, and on /clock the
            # update and its hardware's stamp can read different physics steps
            # (docs/ros2_control.md): there every node takes the system clock, as on the robot.
            'use_sim_time', default_value=PythonExpression(
                ["'false' if '", LaunchConfiguration('ros2_control', default='false'),
                 "' == 'true' else 'true'"]), choices=['true', 'false'],
            description='true: every node but sim_node and the joy node runs on /clock, '
                        'which sim_node publishes (see sim_clock). Default: true, false with '
                        'ros2_control:=true (docs/ros2_control.md)'),
        DeclareLaunchArgument(
            'sim_clock', default_value=use_sim_time, choices=['true', 'false'],
            description='true: sim_node publishes /clock (publish_clock). Default: '
                        'use_sim_time. Set false to play a bag with --clock instead'),
        DeclareLaunchArgument(
            'gui', default_value='false', choices=['true', 'false'],
            description='true: open the PyBullet GUI window of sim_node (needs a display)'),
        DeclareLaunchArgument(
            'scene', default_value=scene_default(
                [sim_yaml, scene_yaml, LaunchConfiguration('params_file')],
                fallback=SimNodeSettings().scene),
            description='sim_node scene: flat (no objects) or any of cubes, cans, step, seek, '
                        "comma separated. Default: the parameter files', else sim_node's ("
                        'cubes, 10 m ahead, which the thesis gait reaches after about 25 s; '
                        'measure with scene:=flat)'),
        DeclareLaunchArgument(
            'rviz', default_value='true', choices=['true', 'false'],
            description='true: start RViz with rviz/snake.rviz (odom frame, robot model, TF, '
                        'odometry, head camera)'),
    ] + ros2_control_arguments()
    robot = GroupAction([
        PushRosNamespace(LaunchConfiguration('namespace')),
        # Applies to every node below; nodes that own a clock override it.
        SetParameter(name='use_sim_time', value=use_sim_time),
        Node(
            package=PACKAGE, executable='sim_node', name='sim_node', output='screen',
            parameters=[sim_yaml, scene_yaml, LaunchConfiguration('params_file'), {
                'gui': ParameterValue(LaunchConfiguration('gui'), value_type=bool),
                'publish_clock': ParameterValue(LaunchConfiguration('sim_clock'),
                                                value_type=bool),
                'scene': ParameterValue(LaunchConfiguration('scene'), value_type=str),
                # The simulation is the clock source: it runs on wall time itself.
                'use_sim_time': False,
            }],
            ros_arguments=['--log-level', LaunchConfiguration('log_level')]),
        *command_chain(),
        *seek_nodes(),
        OpaqueFunction(function=description_nodes),
        OpaqueFunction(function=ros2_control_nodes),
    ])
    return LaunchDescription(arguments + [robot])
