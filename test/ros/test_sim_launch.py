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
sim.launch.py as a user starts it (joy:=false rviz:=false), with stock teleop_twist_joy.

One launch, checked in order: every node comes up; the topics run at their rates (from
their sim-time stamps); TF is one tree odom -> base_link -> every URDF link;
`ros2 param describe` shows ranges; /diagnostics carries sim_node's status; a Joy stream
with the deadman held drives the snake forward and releasing it stops it (recorded with
`ros2 bag record`); teleop_twist_joy drives it through cmd_vel; the recorded
joint_commands played with `ros2 bag play` into a fresh sim_node move that one too;
gait_node's ros2_control outputs, off by default, come on with `ros2 param set`. At
the end launch_testing stops the launch with SIGINT: every process exits 0 and prints no
traceback.
"""

import math
import os
import tempfile
import time
import unittest

import pytest
import ros_env

if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)

import launch  # noqa: E402, I100
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_ros.actions  # noqa: E402
import launch_testing  # noqa: E402
import launch_testing.actions  # noqa: E402

NS = '/snake'
BAG_DIR = tempfile.mkdtemp(prefix='snake_ros_test_')
# config/teleop/game_controller.yaml: deadman button 9 (LB), omega on axis 1. The test's
# params_file moves the deadman to button 8: a user's mapping must win over the packaged one.
DEADMAN, OMEGA_AXIS = 8, 1
TWIST_ENABLE, TWIST_AXIS = 0, 1
TWIST_SPEED_M_S = 0.2


def _params_file():
    # The packaged snake.yaml plus a user's own pad mapping (the deadman on button 8).
    with open(ros_env.share_file('config', 'snake.yaml')) as f:
        text = f.read()
    path = os.path.join(BAG_DIR, 'my_params.yaml')
    with open(path, 'w') as f:
        f.write(text + f'\n/**/teleop_node:\n  ros__parameters:\n    enable_button: {DEADMAN}\n')
    return path


@pytest.mark.launch_test
def generate_test_description():
    sim = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('sim.launch.py')),
        launch_arguments={'joy': 'false', 'rviz': 'false', 'scene': 'flat',
                          'params_file': _params_file()}.items())
    # The stock teleop: its own Joy topic, so teleop_node does not see this pad.
    twist = launch_ros.actions.Node(
        package='teleop_twist_joy', executable='teleop_node', name='teleop_twist_joy',
        namespace='snake', remappings=[('joy', 'joy_twist')], output='screen',
        parameters=[{'require_enable_button': True, 'enable_button': TWIST_ENABLE,
                     'axis_linear.x': TWIST_AXIS, 'scale_linear.x': TWIST_SPEED_M_S,
                     'axis_angular.yaw': 0, 'scale_angular.yaw': 0.0}])
    return launch.LaunchDescription([sim, twist, launch_testing.actions.ReadyToTest()])


def _joy(deadman_button, axis, value):
    from sensor_msgs.msg import Joy
    msg = Joy()
    msg.axes = [0.0] * 8
    msg.buttons = [0] * 16
    msg.axes[axis] = value
    if deadman_button is not None:
        msg.buttons[deadman_button] = 1
    return msg


class TestSimLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Image, Imu, JointState, Joy
        import tf2_ros
        cls.ros = ros_env.Listener('snake_launch_test')
        node = cls.ros.node
        cls.topics = {
            'joint_states': cls.ros.listen(JointState, f'{NS}/joint_states'),
            'joint_commands': cls.ros.listen(JointState, f'{NS}/joint_commands'),
            'gait/state': cls.ros.listen(JointState, f'{NS}/gait/state'),
            'odom': cls.ros.listen(Odometry, f'{NS}/odom'),
            'body/odom': cls.ros.listen(Odometry, f'{NS}/body/odom'),
            'head/imu': cls.ros.listen(Imu, f'{NS}/head/imu', ros_env.best_effort()),
            'head_camera/image_raw': cls.ros.listen(Image, f'{NS}/head_camera/image_raw',
                                                    ros_env.best_effort(100)),
        }
        cls.clock = cls.ros.listen(Clock, '/clock')
        cls.diagnostics = cls.ros.listen(DiagnosticArray, '/diagnostics')
        cls.joy = node.create_publisher(Joy, f'{NS}/joy', 10)
        cls.joy_twist = node.create_publisher(Joy, f'{NS}/joy_twist', 10)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer, node)

    @classmethod
    def tearDownClass(cls):
        cls.ros.close()

    # helpers ---------------------------------------------------------------------------
    def _latest(self, topic):
        with self.ros.lock:
            return self.topics[topic][-1][1] if self.topics[topic] else None

    def _omega(self):
        state = self._latest('gait/state')
        return dict(zip(state.name, state.position))['omega'] if state else None

    def _body_xy(self):
        p = self._latest('body/odom').pose.pose.position
        return p.x, p.y

    def _drive(self, publisher, msg, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            publisher.publish(msg)
            time.sleep(0.05)

    def _moved_forward(self, before, after):
        # The body heads +x at start (start_heading_rad 0): forward is +x.
        return after[0] - before[0]

    # tests, in order -------------------------------------------------------------------
    def test_1_every_node_comes_up(self):
        expected = {'sim_node', 'gait_node', 'teleop_node', 'robot_state_publisher',
                    'teleop_twist_joy'}
        self.assertIs(self.ros.wait_for_nodes(NS, expected), True)
        self.assertTrue(self.ros.wait_for(
            lambda: all(len(v) > 20 for v in self.topics.values()), 60.0),
            {k: len(v) for k, v in self.topics.items()})

    def test_2_topics_at_their_rates(self):
        time.sleep(3.0)
        with self.ros.lock:
            got = {k: list(v[-300:]) for k, v in self.topics.items()}
        expected = {'joint_states': 50.0, 'joint_commands': 50.0, 'gait/state': 50.0,
                    'odom': 50.0, 'body/odom': 50.0, 'head/imu': 100.0,
                    'head_camera/image_raw': 30.0}
        # over the last 2 s of sim time of each stream
        rates = {k: ros_env.stamp_rate_hz(got[k][-int(2 * hz):]) for k, hz in expected.items()}
        for topic, hz in expected.items():
            self.assertAlmostEqual(rates[topic], hz, delta=0.12 * hz,
                                   msg=f'{topic}: {rates}')
        self.assertGreater(len(self.clock), 100)   # sim_node owns time: /clock
        # Odometry covariances: ground truth (tiny, not 0 = unknown); body/odom carries no
        # angular velocity, so its variance says so.
        head, body = self._latest('odom'), self._latest('body/odom')
        for i in range(6):
            self.assertTrue(0.0 < head.pose.covariance[7 * i] < 1e-6)
            self.assertTrue(0.0 < head.twist.covariance[7 * i] < 1e-6)
        self.assertGreater(min(body.twist.covariance[21], body.twist.covariance[35]), 1e3)
        self.assertLess(body.twist.covariance[0], 1e-6)

    def test_3_tf_is_one_tree_from_odom_to_every_link(self):
        import rclpy.time
        from snake_description.urdf import build_urdf, segment_link
        import xml.etree.ElementTree as ET
        links = [e.get('name') for e in ET.fromstring(build_urdf(n_segments=9)).iter('link')]
        self.assertIn(segment_link(9), links)

        def all_known():
            return all(self.tf_buffer.can_transform('odom', link, rclpy.time.Time())
                       for link in links)
        self.assertTrue(self.ros.wait_for(all_known, 20.0),
                        self.tf_buffer.all_frames_as_string())
        import yaml
        frames = yaml.safe_load(self.tf_buffer.all_frames_as_yaml())
        # One tree: every frame's parent chain ends at odom, base_link's parent is odom.
        self.assertEqual(frames['base_link']['parent'], 'odom')
        for frame in frames:
            chain, f = [], frame
            while f in frames:
                chain.append(f)
                f = frames[f]['parent']
                self.assertLess(len(chain), 100)
            self.assertEqual(f, 'odom', f'{frame}: {chain}')
        # The head's pose in TF is the head odometry.
        t = self.tf_buffer.lookup_transform('odom', 'base_link', rclpy.time.Time())
        odom = self._latest('odom').pose.pose.position
        self.assertLess(math.hypot(t.transform.translation.x - odom.x,
                                   t.transform.translation.y - odom.y), 0.05)

    def test_4_param_describe_shows_ranges(self):
        r = ros_env.ros2('param', 'describe', f'{NS}/gait_node', 'alpha', 'rate_hz',
                         '--no-daemon', timeout=20.0, retries=2)
        self.assertIn('Parameter name: alpha', r.stdout)
        self.assertIn('Min value: 0.0', r.stdout)
        self.assertIn('Max value: 3.14159', r.stdout)
        self.assertIn('Max value: 1000.0', r.stdout)
        r = ros_env.ros2('param', 'describe', f'{NS}/sim_node', 'spacing_m', '--no-daemon',
                         timeout=20.0, retries=2)
        self.assertIn('Read only: true', r.stdout.replace('Read only: True', 'Read only: true'))
        self.assertIn('Min value: 0.01', r.stdout)

    def test_5_diagnostics_on_the_absolute_topic(self):
        from diagnostic_msgs.msg import DiagnosticStatus

        def sim_status():
            for _t, arr in reversed(self.diagnostics):
                for st in arr.status:
                    if st.name == 'sim_node: simulation':
                        return st
            return None
        self.assertTrue(self.ros.wait_for(lambda: sim_status() is not None, 10.0),
                        [s.name for _t, a in self.diagnostics for s in a.status])
        st = sim_status()
        self.assertEqual(st.hardware_id, 'pybullet')
        self.assertIn(st.level, (DiagnosticStatus.OK, DiagnosticStatus.WARN))
        values = {kv.key: kv.value for kv in st.values}
        self.assertGreater(float(values['sim_time_s']), 1.0)
        self.assertIn('real_time_factor', values)

    def test_6_joy_deadman_drives_forward_and_release_stops(self):
        bag = os.path.join(BAG_DIR, 'driven')
        recorder = ros_env.start('ros2', 'bag', 'record', '-o', bag,
                                 f'{NS}/joint_commands', log_path=bag + '.log')
        time.sleep(2.0)
        before = self._body_xy()
        self._drive(self.joy, _joy(DEADMAN, OMEGA_AXIS, 1.0), 8.0)
        omega = self._omega()
        after = self._body_xy()
        self.assertGreater(omega, 1.0)
        self.assertGreater(self._moved_forward(before, after), 0.05, (before, after))
        # Released (deadman up, stick still pushed): omega ramps to 0 and the body stops.
        self._drive(self.joy, _joy(None, OMEGA_AXIS, 1.0), 4.0)
        self.assertAlmostEqual(self._omega(), 0.0, delta=0.01)
        stopped = self._body_xy()
        time.sleep(1.5)
        self.assertLess(math.dist(stopped, self._body_xy()), 0.01)
        rc, out = ros_env.stop(recorder)
        self.assertEqual(rc, 0, out)
        info = ros_env.ros2('bag', 'info', bag).stdout
        self.assertIn(f'{NS}/joint_commands', info)
        count = int(info.split('Count:')[1].split()[0])
        self.assertGreater(count, 200)   # 50 Hz for about 12 s

    def test_7_teleop_twist_joy_drives_through_cmd_vel(self):
        before = self._body_xy()
        self._drive(self.joy_twist, _joy(TWIST_ENABLE, TWIST_AXIS, 1.0), 6.0)
        # omega = cmd_vel_omega_gain * linear.x, the gain derived from the robot's size.
        self.assertGreater(self._omega(), 1.0)
        self.assertGreater(self._moved_forward(before, self._body_xy()), 0.03)
        self._drive(self.joy_twist, _joy(None, TWIST_AXIS, 0.0), 0.5)

    def test_8_bag_play_of_joint_commands_moves_a_fresh_sim(self):
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        replay_js = self.ros.listen(JointState, '/replay/joint_states')
        replay_odom = self.ros.listen(Odometry, '/replay/body/odom')
        sim = ros_env.start(
            'ros2', 'run', 'snake_robot', 'sim_node', '--ros-args', '-r', '__ns:=/replay',
            '-p', 'camera_enabled:=false', '-p', 'scene:=flat',
            log_path=os.path.join(BAG_DIR, 'replay_sim.log'))
        try:
            self.assertTrue(self.ros.wait_for(lambda: len(replay_odom) > 10, 60.0))
            with self.ros.lock:
                start = replay_odom[-1][1].pose.pose.position
            ros_env.ros2('bag', 'play', os.path.join(BAG_DIR, 'driven'), '--remap',
                         f'{NS}/joint_commands:=/replay/joint_commands', timeout=90.0)
            with self.ros.lock:
                end = replay_odom[-1][1].pose.pose.position
                swing = max(abs(dict(zip(m.name, m.position))['joint_4_yaw'])
                            for _t, m in replay_js[-500:])
            self.assertGreater(swing, 0.2)     # the joints followed the played commands
            self.assertGreater(end.x - start.x, 0.05, (start, end))
        finally:
            rc, out = ros_env.stop(sim)
        self.assertEqual(rc, 0, out)
        for bad in ros_env.BAD_OUTPUT:
            self.assertNotIn(bad, out)

    def test_9a_launch_arguments_reach_the_nodes(self):
        # scene:=flat reaches sim_node; the params_file's pad mapping beats the packaged one.
        r = ros_env.ros2('param', 'get', f'{NS}/sim_node', 'scene', '--no-daemon',
                         timeout=20.0, retries=2)
        self.assertIn('flat', r.stdout)
        r = ros_env.ros2('param', 'get', f'{NS}/teleop_node', 'enable_button', '--no-daemon',
                         timeout=20.0, retries=2)
        self.assertIn(str(DEADMAN), r.stdout)

    def test_9_ros2_control_outputs_switched_on_live(self):
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory
        fwd = self.ros.listen(Float64MultiArray, f'{NS}/forward_position_controller/commands')
        traj = self.ros.listen(JointTrajectory,
                               f'{NS}/joint_trajectory_controller/joint_trajectory')
        time.sleep(1.0)
        self.assertFalse(fwd or traj)     # off by default
        for name, value in (('forward_command_topic', 'forward_position_controller/commands'),
                            ('trajectory_topic',
                             'joint_trajectory_controller/joint_trajectory')):
            ros_env.ros2('param', 'set', f'{NS}/gait_node', name, value, '--no-daemon',
                         timeout=20.0, retries=2)
        self.assertTrue(self.ros.wait_for(lambda: len(fwd) > 10 and len(traj) > 10, 20.0))
        with self.ros.lock:
            last = traj[-1][1]
            self.assertEqual(len(fwd[-1][1].data), 16)
        self.assertEqual(last.joint_names, self._latest('joint_commands').name)
        # A segment: the tick's targets now, then every two ticks on to 1 s ahead
        # (snake_gait.ros2_control.stream_segment).
        self.assertEqual(len(last.points), 26)
        self.assertEqual(last.points[1].time_from_start.nanosec, 40_000_000)
        end = last.points[-1].time_from_start
        self.assertEqual((end.sec, end.nanosec), (1, 0))


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
