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
    """Return {controller: state} from `ros2 control list_controllers` ({} if no answer)."""
    import subprocess
    try:
        r = ros_env.ros2('control', 'list_controllers', '-c', controller_manager,
                         timeout=30.0, check=False)
    except subprocess.TimeoutExpired:     # its response lost (see switch_controllers)
        return {}
    out = {}
    for line in re.sub(r'\x1b\[[0-9;]*m', '', r.stdout).splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[-1] in ('active', 'inactive', 'unconfigured'):
            out[parts[0]] = parts[-1]
    return out


def wait_for_controller_states(want, timeout_s=90.0,
                               controller_manager='/snake/controller_manager'):
    """Poll `ros2 control list_controllers` until it shows want; return {name: state} of want."""
    import time
    deadline = time.monotonic() + timeout_s
    states = {}
    while time.monotonic() < deadline:
        states = controller_states(controller_manager)
        if all(states.get(k) == v for k, v in want.items()):
            break
        time.sleep(1.0)
    return {k: states.get(k) for k in want}


def stream_errors(gait, sent):
    """
    Return [(delay s, RMS error rad)] of each command the hardware sent against the gait's.

    gait: gait_node's joint_commands (positions and velocities, stamped at their ticks);
    sent: the hardware's joint_commands (stamped at the update that sent them). Each sent
    command against the newest tick stamped at or before it (snake_gait.ros2_control.
    stream_error), the commands after the last tick left out (its successor may be the one).
    """
    from snake_gait.ros2_control import stream_error

    def stamp(msg):
        return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    ticks = sorted((stamp(m), dict(zip(m.name, zip(m.position, m.velocity)))) for m in gait
                   if len(m.velocity) == len(m.position) == len(m.name))
    out = []
    for msg in sent:
        t = stamp(msg)
        before = [k for k in ticks if k[0] <= t + 1e-9]
        if len(before) > 1 and len(before) < len(ticks):
            e = stream_error(before[-1][0], before[-1][1], t, dict(zip(msg.name, msg.position)))
            if e is not None:
                out.append(e)
    return out


def switch_controllers(deactivate, activate, controller_manager='/snake/controller_manager'):
    """
    `ros2 control switch_controllers`, until list_controllers shows the switch made.

    Fast DDS can drop the response to a client it has only just matched (ros2/rcl#1166):
    the CLI then waits for ever although the switch was made, or, when the request itself
    was lost, nothing changed. So each try is bounded, and the controllers' states decide:
    switched, done; not switched, ask again (three tries).
    """
    import subprocess
    deactivate, activate = list(deactivate), list(activate)
    want = {**dict.fromkeys(deactivate, 'inactive'), **dict.fromkeys(activate, 'active')}
    tries = []
    for _attempt in range(3):
        try:
            r = ros_env.ros2('control', 'switch_controllers', '-c', controller_manager,
                             '--deactivate', *deactivate, '--activate', *activate,
                             timeout=20.0, check=False)
            tries.append(f'rc {r.returncode}: {(r.stdout + r.stderr).strip()[-300:]}')
        except subprocess.TimeoutExpired:
            tries.append('no answer in 20 s')
        states = wait_for_controller_states(want, 10.0, controller_manager)
        if states == want:
            return
    raise AssertionError(f'switch_controllers {want}: still {states} after {tries}')
