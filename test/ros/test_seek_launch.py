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
sim.launch.py seek:=true as a user starts it (joy:=false rviz:=false).

The nodes come up (target_node and seek_node beside the usual ones); target_node publishes
the red can of the 'seek' scene, about 20 deg to the left, in the camera's optical frame;
seek_node drives nothing until its seek/enable service (a rclpy client here, as `ros2
service call` would) says so, then steers
left and the snake moves; disabled again it stops. At the end launch_testing stops the
launch with SIGINT: every process exits 0 and prints no traceback.
"""

import math
import time
import unittest

import pytest
import ros_env

if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)

import launch  # noqa: E402, I100
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_testing  # noqa: E402
import launch_testing.actions  # noqa: E402

NS = '/snake'


@pytest.mark.launch_test
def generate_test_description():
    sim = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('sim.launch.py')),
        launch_arguments={'seek': 'true', 'joy': 'false', 'rviz': 'false'}.items())
    return launch.LaunchDescription([sim, launch_testing.actions.ReadyToTest()])


class TestSeekLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from geometry_msgs.msg import PointStamped
        from nav_msgs.msg import Odometry
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image, JointState
        from std_msgs.msg import String
        from std_srvs.srv import SetBool
        cls.ros = ros_env.Listener('snake_seek_launch_test')
        cls.images = cls.ros.listen(Image, f'{NS}/head_camera/image_raw',
                                    ros_env.best_effort(1000))
        cls.client = cls.ros.node.create_client(SetBool, f'{NS}/seek/enable')
        cls.targets = cls.ros.listen(PointStamped, f'{NS}/target')
        cls.commands = cls.ros.listen(JointState, f'{NS}/gait/command')
        cls.debug = cls.ros.listen(Image, f'{NS}/head_camera/target_image',
                                   ros_env.best_effort(10))
        cls.body = cls.ros.listen(Odometry, f'{NS}/body/odom')
        cls.head = cls.ros.listen(Odometry, f'{NS}/odom')
        cls.states = cls.ros.listen(String, f'{NS}/seek/state', QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))

    @classmethod
    def tearDownClass(cls):
        cls.ros.close()

    def _enable(self, on):
        """Call seek/enable as `ros2 service call` would; return the response."""
        from std_srvs.srv import SetBool
        return self.ros.call(self.client, SetBool.Request(data=on), 'seek/enable')

    def _state(self):
        # No lock: wait_for holds it while it calls a predicate (a list read is atomic).
        states = list(self.states)
        return states[-1][1].data if states else None

    def test_1_the_nodes_come_up_and_the_target_is_published(self):
        expected = {'sim_node', 'gait_node', 'teleop_node', 'target_node', 'seek_node'}
        self.assertIs(self.ros.wait_for_nodes(NS, expected), True)
        self.assertTrue(self.ros.wait_for(lambda: len(self.targets) > 20, 60.0),
                        f'{len(self.targets)} targets')
        from snake_description.urdf import camera_offset
        from snake_seek.detector import Detection
        from snake_sim.physics.scene import seek_layout
        with self.ros.lock:
            msg = self.targets[-1][1]
            # The head's pose at the image's time (odom is the head, base_link, in sim time).
            pose = min(self.head, key=lambda p: abs(ros_env.stamp_s(p[1]) -
                                                    ros_env.stamp_s(msg)))[1].pose.pose
        self.assertEqual(msg.header.frame_id, 'head_camera_optical_frame')
        d = Detection.from_point_optical((msg.point.x, msg.point.y, msg.point.z))
        # The truth: the can from the camera, in the head's heading (the resting gait's
        # S-shape turns the head away from the start heading, so not simply 20 deg).
        q = pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        cx = camera_offset()[0]
        eye = (pose.position.x + cx * math.cos(yaw), pose.position.y + cx * math.sin(yaw))
        can = seek_layout().can_xy
        truth = math.degrees(math.atan2(can[1] - eye[1], can[0] - eye[0]) - yaw)
        self.assertAlmostEqual(math.degrees(d.bearing_rad), truth, delta=2.0)
        self.assertTrue(1.5 < d.distance_m < 3.5, d.distance_m)
        # Detection rate through the nodes: targets per camera image over 3 s, the can in
        # full view of the resting snake (some images can be lost on a loaded machine).
        with self.ros.lock:
            n_img, n_tgt = len(self.images), len(self.targets)
        time.sleep(3.0)
        with self.ros.lock:
            images = self.images[n_img:]
            targets = self.targets[n_tgt:]
        rate = len(targets) / max(1, len(images))
        # Latency of target_node: a target's arrival here after its image's (same stamp).
        arrival = {ros_env.stamp_s(m): t for t, m in images}
        lag = sorted(t - arrival[ros_env.stamp_s(m)] for t, m in targets
                     if ros_env.stamp_s(m) in arrival)
        median = lag[len(lag) // 2] * 1e3 if lag else float('nan')
        print(f'through the launch: {len(images)} images, {len(targets)} targets in 3 s, '
              f'detection rate {rate:.2f}, target stamp rate '
              f'{ros_env.stamp_rate_hz(targets):.1f} Hz, target after its image: median '
              f'{median:.1f} ms, max {lag[-1] * 1e3 if lag else float("nan"):.1f} ms')
        self.assertGreater(rate, 0.8)
        self.assertGreater(len(targets), 20)
        self.assertTrue(self.ros.wait_for(lambda: self.debug, 10.0), 'no debug image')

    def test_2_nothing_drives_until_the_service_enables_the_seek(self):
        time.sleep(2.0)
        self.assertEqual(self.commands, [], 'gait/command before the seek was enabled')
        self.assertEqual(self._state(), 'idle')
        with self.ros.lock:
            start = self.body[-1][1].pose.pose.position
        r = self._enable(True)
        self.assertTrue(r.success)
        self.assertEqual(r.message, 'seek enabled')
        self.assertTrue(self.ros.wait_for(lambda: len(self.commands) > 20, 20.0))
        self.assertTrue(self.ros.wait_for(lambda: self._state() == 'approach', 10.0),
                        self._state())
        # Steering left, toward the can (20 deg left): gamma = turn_gain (0.3 in
        # config/seek.yaml) x the bearing averaged over bearing_window_s, so it grows over
        # the first commands of the approach; on balance it is positive.
        self.ros.wait_for_left_steering(self.commands)
        time.sleep(4.0)
        with self.ros.lock:
            end = self.body[-1][1].pose.pose.position
        self.assertGreater(math.hypot(end.x - start.x, end.y - start.y), 0.2)

    def test_3_disabled_it_stops_and_falls_silent(self):
        r = self._enable(False)
        self.assertEqual(r.message, 'seek disabled')
        time.sleep(1.0)
        with self.ros.lock:
            n = len(self.commands)
            last = dict(zip(self.commands[-1][1].name, self.commands[-1][1].position))
        self.assertEqual(last['omega'], 0.0)
        time.sleep(1.5)
        self.assertEqual(len(self.commands), n)
        self.assertEqual(self._state(), 'idle')


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
