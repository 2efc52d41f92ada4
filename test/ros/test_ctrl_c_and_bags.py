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
Ctrl-C of `ros2 launch` in a terminal, and the bags snake-sim writes with rosbags.

Ctrl-C: the terminal sends SIGINT to the whole process group (ros2 launch and every
node), then launch sends its own; every node must exit 0 ("process has finished
cleanly"), with no "process has died" and no traceback.

Bags: `snake-sim` writes a rosbag2 (MCAP) with the rosbags library, without ROS; `ros2 bag
info` reads it and `ros2 bag play` publishes its messages, which a subscriber receives
typed, with the recorded stamps.
"""

import os
import re
import subprocess
import time

import pytest
import ros_env

if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)

NODES = ('sim_node', 'gait_node', 'teleop_node', 'robot_state_publisher')


def test_ctrl_c_of_ros2_launch_exits_every_node_cleanly(tmp_path):
    proc = ros_env.start('ros2', 'launch', 'snake_robot', 'sim.launch.py', 'joy:=false',
                         'rviz:=false', log_path=tmp_path / 'launch.log')
    deadline = time.monotonic() + 90.0
    text = ''
    while time.monotonic() < deadline and proc.poll() is None:
        text = (tmp_path / 'launch.log').read_text()
        if all(f'[{n}]' in text or f'.{n}]' in text for n in NODES[:3]) and \
                'Robot initialized' in text:
            break
        time.sleep(0.5)
    time.sleep(3.0)                   # running: timers, publishers, the physics
    rc, out = ros_env.stop(proc, timeout=30.0)
    assert rc == 0, out
    for bad in ros_env.BAD_OUTPUT:
        assert bad not in out, out
    finished = re.findall(r'\[INFO\] \[(\w+)-\d+\]: process has finished cleanly', out)
    assert sorted(finished) == sorted(NODES), out


def test_ros2_bag_info_and_play_of_a_snake_sim_bag(tmp_path):
    from sensor_msgs.msg import JointState
    out = tmp_path / 'run'
    r = subprocess.run(['ros2', 'run', 'snake_robot', 'snake-sim', '--duration-s', '3',
                        '--no-video', '--no-camera', '--scene', 'flat', '--out', str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    bag = out / 'bag'
    assert bag.is_dir(), os.listdir(out)
    info = ros_env.ros2('bag', 'info', str(bag)).stdout
    assert re.search(r'Storage id: +mcap', info), info
    counts = dict(re.findall(r'Topic: (\S+) +\| Type: \S+ +\| Count: (\d+)', info))
    for topic in ('/snake/joint_commands', '/snake/joint_states', '/snake/odom',
                  '/snake/head/imu', '/tf'):
        assert int(counts.get(topic, 0)) > 50, info
    listener = ros_env.Listener('bag_play_test')
    try:
        got = listener.listen(JointState, '/snake/joint_commands')
        # --delay: the player's publisher and this subscription discover each other before
        # the first message (a CI run lost the first 42 of 149 without it).
        ros_env.ros2('bag', 'play', str(bag), '--topics', '/snake/joint_commands',
                     '--delay', '2', timeout=60.0)
        assert listener.wait_for(lambda: len(got) >= 0.9 * int(
            counts['/snake/joint_commands']), 5.0), (len(got), counts)
        msg = got[-1][1]
        assert len(msg.name) == 16 and len(msg.position) == 16
        # the stamps are the run's simulation time (seconds from 0)
        assert 2.0 < ros_env.stamp_s(msg) <= 3.5
    finally:
        listener.close()
