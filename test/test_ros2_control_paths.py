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
The pieces of the ros2_control path that run without a controller_manager, in-process.

The gait resumes from where the joints are (GaitGenerator.resume_from) at no more than the
servo speed; gait_node sends the velocities beside the positions (forward_velocity_topic);
sim_node follows a command that topic-based hardware re-sends every update from its first
copy, not from each copy. The whole path is test/ros/test_ros2_control_launch.py.
"""

import numpy as np
import pytest

from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams


def test_resume_from_reaches_the_gait_at_the_servo_speed_and_refuses_bad_input():
    params = GaitParams(omega=3.0, alpha=0.7)
    gen = GaitGenerator(params, start_at_rest=False)
    ref = GaitGenerator(params, start_at_rest=False)
    dt = 0.02
    for _ in range(100):
        gen.step(dt)
        ref.step(dt)
    home = np.zeros(len(gen.names))
    gen.resume_from(home)
    last = home
    v_max = params.servo_max_speed_rad_s
    steps = []
    for _ in range(100):
        out = gen.step(dt)
        want = ref.step(dt)
        steps.append(np.abs(out.positions - last).max() / dt)
        last = out.positions
    # No joint faster than the servo, and the gait's pose again within the 2 s.
    assert max(steps) <= v_max * (1 + 1e-9)
    assert max(steps) > 0.9 * v_max            # it did have to catch up at full speed
    assert np.abs(out.positions - want.positions).max() < 1e-9
    with pytest.raises(ValueError, match='3 positions for 16 joints'):
        gen.resume_from([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match='not all finite'):
        gen.resume_from([float('nan')] * 16)


def test_gait_node_sends_velocities_beside_the_positions(ros):
    pytest.importorskip('rclpy')
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from snake_gait.gait_node import GaitNode
    from std_msgs.msg import Float64MultiArray
    params = [Parameter('omega', value=2.0), Parameter('alpha', value=0.5),
              Parameter('forward_command_topic', value='fwd/commands'),
              Parameter('forward_velocity_topic', value='vel/commands')]
    ros.add(GaitNode(context=ros.context, parameter_overrides=params))
    cmds = ros.listen(JointState, 'joint_commands')
    pos = ros.listen(Float64MultiArray, 'fwd/commands')
    vel = ros.listen(Float64MultiArray, 'vel/commands')
    assert ros.spin_until(lambda: len(pos) > 20 and len(vel) > 20, 10.0)
    ros.spin_for(0.0)
    by_pos = {tuple(c.position): tuple(c.velocity) for c in cmds}
    matched = [tuple(v.data) == by_pos.get(tuple(p.data)) for p, v in zip(pos[-10:], vel[-10:])]
    assert sum(matched) >= 8      # the same tick's pair (a late one may be cut at the end)
    assert max(abs(x) for x in vel[-1].data) > 0.05


def test_sim_node_follows_a_re_sent_command_from_its_first_copy(ros):
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from snake_common.joints import joint_names
    from snake_sim import sim_node
    names = joint_names(9)
    overrides = {'real_time': True, 'scene': 'flat', 'camera_enabled': False,
                 'command_extrapolation_s': 0.2, 'command_timeout_s': 0.0}
    ros.add(sim_node.SimNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in overrides.items()]))
    states = ros.listen(JointState, 'joint_states')
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    msg = JointState()
    msg.name = names
    msg.position = [0.0] * len(names)
    msg.velocity = [1.0] + [0.0] * (len(names) - 1)    # joint_1_yaw at 1 rad/s
    # The same command every 10 ms for 0.6 s, as topic-based hardware sends it (each copy
    # stamped anew; here unstamped, so each counts from its arrival).
    for _ in range(60):
        pub.publish(msg)
        ros.spin_for(0.01)
    # While the copies still come (the last one 10 ms ago): from the first copy, 1 rad/s for
    # command_extrapolation_s, then held; restarted at every copy it would stay within about
    # 10 ms of travel (0.01 rad).
    yaw = states[-1].position[list(states[-1].name).index('joint_1_yaw')]
    assert yaw == pytest.approx(0.2, abs=0.03)


def test_gait_node_without_controller_manager_msgs_says_so_and_always_publishes(ros):
    import importlib.util
    if importlib.util.find_spec('controller_manager_msgs') is not None:
        pytest.skip('controller_manager_msgs is installed here: test_ros2_control_launch.py '
                    'covers the watch')
    from rclpy.parameter import Parameter
    from snake_gait.gait_node import GaitNode
    from std_msgs.msg import Float64MultiArray
    params = [Parameter('omega', value=2.0),
              Parameter('forward_command_topic', value='fwd/commands'),
              Parameter('controller_manager', value='controller_manager')]
    node = ros.add(GaitNode(context=ros.context, parameter_overrides=params))
    pos = ros.listen(Float64MultiArray, 'fwd/commands')
    assert ros.spin_until(lambda: len(pos) > 5, 10.0)
    assert node._ctrl_active
