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


"""What the ros2_control launch tests share: the skip reason, the controllers' states."""

import re

import ros_env


def control_missing():
    """Return why ros2_control cannot be tested here, or '' if it can."""
    from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    for package in ('controller_manager', 'topic_based_ros2_control',
                    'forward_command_controller', 'joint_trajectory_controller'):
        try:
            get_package_share_directory(package)
        except PackageNotFoundError:
            return (f'{package} is not installed: these tests need ros2_control and '
                    'topic_based_ros2_control (on the bench: its ros2_control layer, which '
                    '.ci/run installs; docs/ros2_control.md)')
    return ''


def controller_states(controller_manager='/snake/controller_manager'):
    """Return {controller: state} from `ros2 control list_controllers`."""
    r = ros_env.ros2('control', 'list_controllers', '-c', controller_manager, timeout=30.0,
                     check=False)
    out = {}
    for line in re.sub(r'\x1b\[[0-9;]*m', '', r.stdout).splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[-1] in ('active', 'inactive', 'unconfigured'):
            out[parts[0]] = parts[-1]
    return out
