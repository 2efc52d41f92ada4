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
The real snake: driver_node, gait_node, teleop_node, a joy node (and optionally RViz).

    ros2 launch snake_robot robot.launch.py port:=/dev/ttyUSB0 protocol:=ssc32
    ros2 launch snake_robot robot.launch.py protocol:=lsc baud:=9600 calibration_file:=my.yaml
    ros2 launch snake_robot robot.launch.py joy_config:=xbox rviz:=true
    ros2 launch snake_robot robot.launch.py seek:=true   # + target_node, seek_node
    ros2 launch snake_robot robot.launch.py --show-args

Every node runs under `namespace` and uses relative topics. driver_node gets
config/driver.yaml, then params_file, then the port / protocol / baud / calibration_file
arguments; it is a lifecycle node started with autostart:=true, so it configures and
activates itself (`ros2 lifecycle set /<namespace>/driver_node deactivate` eases the servos
to neutral).
robot_state_publisher turns the driver's joint_states into TF with the URDF from
snake_description.urdf.build_urdf(n_segments), called in an OpaqueFunction with n_segments read
from params_file. There is no odometry
on the hardware, so RViz is started with base_link (the head) as its fixed frame.
Replay recipes that switch nodes off with teleop:=false, joy:=false, gait_node:=false:
docs/rosbag.md.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.actions import GroupAction
from launch.actions import OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import PushRosNamespace
from launch_ros.actions import SetParameter
from snake_description.launch_support import command_chain, common_arguments, description_nodes
from snake_description.launch_support import driver_actions, seek_nodes
from snake_description.launch_support import ros2_control_arguments, ros2_control_nodes

PACKAGE = 'snake_robot'


def generate_launch_description():
    """Declare the arguments and the nodes of the real snake."""
    arguments = common_arguments() + [
        DeclareLaunchArgument(
            'use_sim_time', default_value='false', choices=['true', 'false'],
            description='true: every node but the joy node runs on /clock; only for playing '
                        'a bag with --clock (docs/rosbag.md)'),
        DeclareLaunchArgument(
            'port', default_value='/dev/ttyUSB0',
            description='serial port of the servo controller (driver_node parameter port)'),
        DeclareLaunchArgument(
            'protocol', default_value='ssc32',
            choices=['ssc32', 'maestro', 'lsc', 'lx16a'],
            description='servo controller protocol (driver_node parameter protocol): ssc32, '
                        'maestro, lsc or lx16a'),
        DeclareLaunchArgument(
            'baud', default_value='',
            description='serial line speed, bit/s (driver_node parameter baud); empty = '
                        'config/driver.yaml (115200: SSC-32U, Maestro, LX-16A; LSC boards '
                        'ship at 9600)'),
        DeclareLaunchArgument(
            'calibration_file', default_value='',
            description='calibration YAML (driver_node parameter calibration_file); empty = '
                        "the protocol's packaged one: seed_robot.yaml (ssc32, maestro), "
                        'seed_robot_lsc16.yaml (lsc, ports from 1), seed_robot_lx16a.yaml '
                        '(lx16a, IDs from 1)'),
        DeclareLaunchArgument(
            'rviz', default_value='false', choices=['true', 'false'],
            description='true: start RViz with rviz/snake.rviz, fixed frame base_link (robot '
                        'model from joint_states, TF)'),
    ] + ros2_control_arguments()
    robot = GroupAction([
        PushRosNamespace(LaunchConfiguration('namespace')),
        SetParameter(name='use_sim_time', value=LaunchConfiguration('use_sim_time')),
        OpaqueFunction(function=driver_actions),
        *command_chain(),
        *seek_nodes(),
        OpaqueFunction(function=ros2_control_nodes),
        # The real robot has no odom frame: RViz shows it from base_link.
        OpaqueFunction(function=description_nodes, kwargs={'fixed_frame': 'base_link'}),
    ])
    return LaunchDescription(arguments + [robot])
