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
The messages the nodes publish, built once for both rclpy and rosbags.

A builder takes a Types (rclpy_types(): the rclpy classes the nodes publish; rosbags_types(
store): rosbags' classes, for the bag snake-sim writes without ROS) and the values, and
returns the message with every field set. The nodes and the bag writer call the same
builders, so a bag holds what the nodes would publish (snake_sim.replay.bag). Stamps are
integer nanoseconds. gait_node's: joint_commands() and gait_state(); sim_node's are in
snake_sim.messages.
"""

import importlib

import numpy as np

# gait/state's names, in gait_node's order (docs/interface.md).
STATE_NAMES = ('omega', 'alpha', 'gamma', 'phase', 'correction', 'correction_g',
               'correction_h', 'caterpillar_weight')


class Types:
    """Message classes by ROS name ('sensor_msgs/msg/Imu'), and the byte-array form."""

    def __init__(self, lookup, uint8s):
        """lookup(name) -> class; uint8s(bytes) -> what the uint8[] fields take."""
        self._lookup = lookup
        self.uint8s = uint8s
        self._cache = {}

    def __call__(self, name):
        """Return the message class of name, e.g. 'sensor_msgs/msg/JointState'."""
        cls = self._cache.get(name)
        if cls is None:
            cls = self._cache[name] = self._lookup(name)
        return cls


def _rclpy_class(name):
    package, _msg, cls = name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), cls)


def rclpy_types():
    """Return the Types of the rclpy message packages (what the nodes publish)."""
    return Types(_rclpy_class, bytes)


def rosbags_types(store):
    """Return the Types of a rosbags typestore (rosbags.typesys.get_typestore(...))."""
    return Types(lambda name: store.types[name],
                 lambda data: np.frombuffer(bytes(data), dtype=np.uint8))


def floats(values):
    """Return values as a float64 array (what float64[] fields take in rclpy and rosbags)."""
    return np.asarray(values if values is not None else (), dtype=np.float64)


def time_msg(t, stamp_ns):
    """Return a builtin_interfaces/Time of stamp_ns (int, ns)."""
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return t('builtin_interfaces/msg/Time')(sec=sec, nanosec=nsec)


def header(t, stamp_ns, frame_id=''):
    """Return a std_msgs/Header."""
    return t('std_msgs/msg/Header')(stamp=time_msg(t, stamp_ns), frame_id=frame_id)


def joint_state(t, stamp_ns, names, position, velocity=(), effort=(), frame_id=''):
    """Return a sensor_msgs/JointState (position rad, velocity rad/s, effort N m)."""
    return t('sensor_msgs/msg/JointState')(
        header=header(t, stamp_ns, frame_id), name=list(names), position=floats(position),
        velocity=floats(velocity), effort=floats(effort))


def joint_commands(t, stamp_ns, out):
    """Return gait_node's joint_commands for the GaitOutput out of the tick at stamp_ns."""
    return joint_state(t, stamp_ns, out.names, out.positions, out.velocities)


def gait_state(t, stamp_ns, out):
    """Return gait_node's gait/state (STATE_NAMES) for the GaitOutput out."""
    return joint_state(t, stamp_ns, STATE_NAMES,
                       [out.omega, out.alpha, out.gamma, out.phase, out.correction,
                        out.correction_g, out.correction_h, out.caterpillar_weight])
