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
The robot's own software in the loop: the real driver_node talking to sim_node over a pty.

driver_node and sim_node (serial_port set) in one rclpy process, a real pseudo-terminal
between them: the driver's bytes meet the simulated board (snake_driver.boards), whose
output pulses move the simulated servos through the calibration. sim_node's joint_states
are remapped to sim/joint_states, as hil.launch.py does (the driver owns joint_states).
"""

import math

import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_driver.driver_node import DriverNode  # noqa: E402
from snake_sim import sim_node  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.sim]


def make_sim(ros, port, protocol, **overrides):
    base = {'scene': 'flat', 'camera_enabled': False, 'serial_port': str(port),
            'serial_protocol': protocol, 'servo_profile': 'lx16a'}
    base.update(overrides)
    node = sim_node.SimNode(
        context=ros.context, parameter_overrides=[Parameter(k, value=v) for k, v in base.items()],
        cli_args=['--ros-args', '-r', 'joint_states:=sim/joint_states'])
    return ros.add(node)


def make_driver(ros, port, protocol, **overrides):
    # The board answers from a thread of this process, which also steps the physics: on a
    # loaded 2-core machine a reply can take longer than the default 0.1 s (as in
    # test/ros/test_robot_launch.py), a slow USB adapter's patience.
    params = {'port': str(port), 'protocol': protocol, 'reconnect.min_backoff_s': 0.02,
              'reconnect.max_backoff_s': 0.1, 'diagnostics_rate_hz': 10.0,
              'shutdown_timeout_s': 2.0, 'reply_timeout_s': 0.5, 'query_rate_hz': 2.0,
              'autostart': True}
    params.update(overrides)
    return ros.add(DriverNode(context=ros.context,
                              parameter_overrides=[Parameter(k, value=v)
                                                   for k, v in params.items()]))


def position(msgs, name):
    msg = msgs[-1]
    return msg.position[list(msg.name).index(name)]


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lsc', 'lx16a'])
def test_the_driver_moves_the_simulated_snake_through_the_serial_line(ros, tmp_path, protocol):
    port = tmp_path / 'ttySIM'
    baud = 9600 if protocol == 'lsc' else 115200     # as the boards ship
    make_sim(ros, port, protocol, serial_baud=baud)
    sim_states = ros.listen(JointState, 'sim/joint_states')
    diags = ros.listen(DiagnosticArray, 'diagnostics')
    make_driver(ros, port, protocol, baud=baud)

    def link_up():
        return any(s.name.startswith('driver_node') and s.message == 'link up'
                   for d in diags for s in d.status)
    assert ros.spin_until(link_up, 10.0)       # the driver found the board and activated
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    msg = JointState()
    msg.name = ['joint_1_yaw', 'joint_4_yaw']
    msg.position = [0.3, -0.2]

    def followed():
        pub.publish(msg)
        return (sim_states and abs(position(sim_states, 'joint_1_yaw') - 0.3) < 0.02
                and abs(position(sim_states, 'joint_4_yaw') + 0.2) < 0.02)
    # The driver eases at its speed limit, the board moves, the servo model follows.
    assert ros.spin_until(followed, 10.0), (
        [(n, round(position(sim_states, n), 4)) for n in ('joint_1_yaw', 'joint_4_yaw')],
        len(sim_states), [(s.name, s.message, {kv.key: kv.value for kv in s.values})
                          for s in diags[-1].status])
    # Not commanded: it comes back to neutral (its neighbours' moves push it within its
    # play and deadband while they move).
    assert ros.spin_until(lambda: abs(position(sim_states, 'joint_2_yaw')) < 0.01, 5.0)


def test_a_gait_through_the_driver_moves_the_simulated_snake(ros, tmp_path):
    from snake_gait.gait_node import GaitNode
    port = tmp_path / 'ttySIM'
    make_sim(ros, port, 'ssc32', servo_profile='hs422')
    odom = ros.listen(Odometry, 'odom')
    make_driver(ros, port, 'ssc32')
    ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('omega', value=1.25 * math.pi), Parameter('alpha', value=0.6),
        Parameter('alpha_rate_rad_s', value=2.0), Parameter('omega_accel_rad_s2', value=20.0)]))
    assert ros.spin_until(lambda: len(odom) > 0, 10.0)
    x0, y0 = odom[-1].pose.pose.position.x, odom[-1].pose.pose.position.y

    def moved():
        p = odom[-1].pose.pose.position
        return math.hypot(p.x - x0, p.y - y0) > 0.05
    assert ros.spin_until(moved, 20.0)


def test_real_time_stays_on_behind_the_serial_line(ros, tmp_path):
    node = make_sim(ros, tmp_path / 'ttySIM', 'ssc32')
    result = node.set_parameters([Parameter('real_time', value=False)])[0]
    assert not result.successful and 'serial_port' in result.reason
    assert node.get_parameter('real_time').value is True


def test_serial_port_refuses_lockstep(ros, tmp_path):
    with pytest.raises(ValueError, match='serial_port needs real_time'):
        sim_node.SimNode(context=ros.context, parameter_overrides=[
            Parameter('serial_port', value=str(tmp_path / 'tty')),
            Parameter('real_time', value=False)])
