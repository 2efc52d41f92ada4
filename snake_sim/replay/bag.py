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
Write an in-process run as the rosbag2 (MCAP) `ros2 bag record -a` would make of the nodes.

The messages are what gait_node, sim_node and robot_state_publisher would have published
during the run (snake_sim.evaluation.topics.TopicLog: their rates, their stamps), built by
the builders the nodes call (snake_gait.messages, snake_sim.messages) on rosbags' classes.
Topics, relative under the namespace (`snake` by default) but for the global TF ones:
joint_commands and gait/state (gait_node), joint_states, odom, body/odom, head/imu,
head_camera/image_raw and head_camera/camera_info (sim_node), robot_description (latched)
and /tf, /tf_static (sim_node and robot_state_publisher). Each topic's offered QoS is in the
metadata (so `ros2 bag play` offers /tf_static and robot_description transient local again),
with `ros_distro: jazzy`. Log times are when a message would reach the recorder (an IMU
sample after its latency), stamps when it was taken; sim time from 0 s: play the bag with
`ros2 bag play --clock`. Not recorded: /clock (`--clock` makes it), /diagnostics.
"""

import pathlib
import typing

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness
from rosbags.interfaces import QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from snake_description.kinematics import Chain
from snake_gait import messages as gait_msgs
from snake_sim import messages as sim_msgs

COMPRESSIONS = ('none', 'zstd')
ROS_DISTRO = 'jazzy'
_DEFAULT = QosTime(0, 0)       # deadline, lifespan, lease: the rmw defaults (not set)


def _qos(reliable=True, depth=10, latched=False):
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               _DEFAULT, _DEFAULT, QosLiveliness.AUTOMATIC, _DEFAULT, False)


RELIABLE = _qos()                                   # the nodes' "reliable" (depth 10)
SENSOR = _qos(reliable=False, depth=5)              # rclpy's qos_profile_sensor_data
TF = _qos(depth=100)                                # tf2_ros' TransformBroadcaster
LATCHED = _qos(depth=1, latched=True)               # /tf_static, robot_description

# topic (relative unless absolute) -> (type, offered QoS profiles: one per publisher)
TOPICS = {
    'joint_commands': ('sensor_msgs/msg/JointState', [RELIABLE]),
    'gait/state': ('sensor_msgs/msg/JointState', [RELIABLE]),
    'joint_states': ('sensor_msgs/msg/JointState', [RELIABLE]),
    'odom': ('nav_msgs/msg/Odometry', [RELIABLE]),
    'body/odom': ('nav_msgs/msg/Odometry', [RELIABLE]),
    'head/imu': ('sensor_msgs/msg/Imu', [SENSOR]),
    'head_camera/image_raw': ('sensor_msgs/msg/Image', [SENSOR]),
    'head_camera/camera_info': ('sensor_msgs/msg/CameraInfo', [SENSOR]),
    'robot_description': ('std_msgs/msg/String', [LATCHED]),
    '/tf': ('tf2_msgs/msg/TFMessage', [TF, TF]),     # sim_node, robot_state_publisher
    '/tf_static': ('tf2_msgs/msg/TFMessage', [LATCHED]),
}


class _JazzyWriter(Writer):
    """rosbags' Writer with `ros_distro: jazzy` in the metadata (rosbags writes its name)."""

    def close(self):
        """Close the bag; the metadata in the MCAP file and metadata.yaml say jazzy."""
        storage: typing.Any = self.storage
        storage_close = storage.close
        storage.close = lambda version, meta: storage_close(version, _jazzy(meta))
        super().close()
        meta = pathlib.Path(self.metapath)
        meta.write_text(_jazzy(meta.read_text('utf8')), 'utf8')


def _jazzy(text):
    return text.replace('ros_distro: rosbags', f'ros_distro: {ROS_DISTRO}')


def _full(namespace, topic):
    if topic.startswith('/'):
        return topic
    ns = namespace.strip('/')
    return f'/{ns}/{topic}' if ns else f'/{topic}'


def bag_events(result, types, namespace='snake'):
    """
    Yield (log time ns, topic, message) of result (an EpisodeResult with topics), unsorted.

    types: a snake_gait.messages.Types. Raises ValueError if the run kept no TopicLog.
    """
    log = result.topics
    if log is None:
        raise ValueError('this run kept no topics: run it with run_episode(record_topics=True)')
    sp = result.sim_params
    ns = sim_msgs.stamp_ns
    urdf = sim_msgs.ros_urdf(sp)
    chain = Chain(urdf)

    def topic(name):
        return _full(namespace, name)

    # Latched, at the start: what robot_state_publisher publishes once.
    yield 0, topic('robot_description'), sim_msgs.string(types, urdf)
    yield 0, '/tf_static', sim_msgs.tf_message(types, 0, chain.fixed)
    for t_s, out in log.gait:
        stamp = ns(t_s)
        yield stamp, topic('joint_commands'), gait_msgs.joint_commands(types, stamp, out)
        yield stamp, topic('gait/state'), gait_msgs.gait_state(types, stamp, out)
    for t_s, state in log.state:
        stamp = ns(t_s)
        for name, msg in zip(('joint_states', 'odom', 'body/odom'),
                             sim_msgs.state_messages(types, stamp, state)):
            yield stamp, topic(name), msg
        yield stamp, '/tf', types('tf2_msgs/msg/TFMessage')(
            transforms=sim_msgs.tf_transforms(types, stamp, state, chain))
        # robot_state_publisher: the moving joints' transforms for each joint_states.
        positions = dict(zip(state.joint_names, state.joint_positions))
        yield stamp, '/tf', sim_msgs.tf_message(types, stamp, chain.moving_transforms(positions))
    for delivery_s, sample, q_cov, w_cov in log.imu:
        yield ns(delivery_s), topic('head/imu'), sim_msgs.imu(types, ns(sample.t_s), sample,
                                                              q_cov, w_cov)
    if result.frames is not None:
        for frame, t_s in zip(result.frames, result.frame_times):
            stamp = ns(float(t_s))
            img, info = sim_msgs.camera_messages(types, stamp, frame, sp)
            yield stamp, topic('head_camera/image_raw'), img
            yield stamp, topic('head_camera/camera_info'), info


def write_bag(result, path, namespace='snake', compression='none'):
    """
    Write result (an EpisodeResult run with record_topics=True) as a rosbag2 MCAP at path.

    compression: 'none' or 'zstd' (each message compressed, as `ros2 bag record
    --compression-mode message --compression-format zstd`). Returns {topic: type} of the
    topics written. Raises ValueError for a run without topics or an unknown compression,
    rosbags.rosbag2.WriterError if path exists.
    """
    if compression not in COMPRESSIONS:
        raise ValueError(f'compression = {compression!r} is not allowed: it must be one of '
                         + ', '.join(COMPRESSIONS))
    store = get_typestore(Stores.ROS2_JAZZY)
    types = gait_msgs.rosbags_types(store)
    events = sorted(((stamp, i, topic, msg) for i, (stamp, topic, msg)
                     in enumerate(bag_events(result, types, namespace))),
                    key=lambda e: (e[0], e[1]))
    used = {_full(namespace, k): v for k, v in TOPICS.items()}
    present = {e[2] for e in events}
    writer = _JazzyWriter(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compression == 'zstd':
        writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    writer.open()
    try:
        conns = {name: writer.add_connection(name, typ, typestore=store,
                                             offered_qos_profiles=qos)
                 for name, (typ, qos) in used.items() if name in present}
        for stamp, _i, topic, msg in events:
            writer.write(conns[topic], stamp, store.serialize_cdr(msg, msg.__msgtype__))
    finally:
        writer.close()
    return {name: typ for name, (typ, _qos) in used.items() if name in present}
