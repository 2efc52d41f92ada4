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
Write an episode as a rosbag2 (MCAP) with the interface spec's message types (no rclpy).

Topics (relative names under the namespace, `snake` by default; TF on the global /tf that
tf2 tools listen to): joint_commands, joint_states, odom, head/imu, gait/state,
head_camera/image_raw, head_camera/camera_info, /tf. Stamps are simulation time from 0 s;
play the bag with `ros2 bag play --clock`.
"""

import math

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from snake_common import quaternion
from snake_sim.physics.sim import camera_intrinsics

STATE_RATE_HZ = 50.0      # joint_states, odom, tf, gait/state, joint_commands
IMU_RATE_HZ = 100.0
GAIT_STATE_NAMES = ('omega', 'alpha', 'gamma', 'phase', 'correction')
ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'
IMU_FRAME = 'head_imu_link'
CAMERA_FRAME = 'head_camera_optical_frame'


def camera_info_matrices(width_px, height_px, hfov_rad):
    """Return (k, r, p) of the head camera as flat lists (row-major 3x3, 3x3, 3x4)."""
    fx, fy, cx, cy = camera_intrinsics(width_px, height_px, hfov_rad)
    k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return k, r, p


def _open_writer(path):
    try:
        return Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    except TypeError:  # rosbags < 0.11 takes no version argument
        return Writer(path, storage_plugin=StoragePlugin.MCAP)  # type: ignore[call-arg]


class _Msgs:
    """Builders of rosbags message objects."""

    def __init__(self, store):
        self.t = store.types
        self.store = store

    def header(self, t_s, frame=''):
        sec = int(math.floor(t_s))
        nsec = int(round((t_s - sec) * 1e9))
        if nsec >= 1000000000:
            sec, nsec = sec + 1, nsec - 1000000000
        return self.t['std_msgs/msg/Header'](
            stamp=self.t['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec), frame_id=frame)

    def vec(self, v):
        return self.t['geometry_msgs/msg/Vector3'](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def quat(self, q):
        return self.t['geometry_msgs/msg/Quaternion'](x=float(q[0]), y=float(q[1]),
                                                      z=float(q[2]), w=float(q[3]))

    def joint_state(self, t_s, names, pos, vel=None):
        return self.t['sensor_msgs/msg/JointState'](
            header=self.header(t_s), name=list(names), position=np.asarray(pos, dtype=float),
            velocity=np.asarray(vel if vel is not None else [], dtype=float),
            effort=np.zeros(0))

    def odom(self, t_s, pos, q, v_world, w_world):
        t = self.t
        r = quaternion.matrix(q)
        pose = t['geometry_msgs/msg/Pose'](
            position=t['geometry_msgs/msg/Point'](x=float(pos[0]), y=float(pos[1]),
                                                  z=float(pos[2])),
            orientation=self.quat(q))
        twist = t['geometry_msgs/msg/Twist'](linear=self.vec(r.T @ v_world),
                                             angular=self.vec(r.T @ w_world))
        return t['nav_msgs/msg/Odometry'](
            header=self.header(t_s, ODOM_FRAME), child_frame_id=BASE_FRAME,
            pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](twist=twist,
                                                             covariance=np.zeros(36)))

    def tf(self, t_s, pos, q):
        t = self.t
        tr = t['geometry_msgs/msg/Transform'](translation=self.vec(pos), rotation=self.quat(q))
        ts = t['geometry_msgs/msg/TransformStamped'](
            header=self.header(t_s, ODOM_FRAME), child_frame_id=BASE_FRAME, transform=tr)
        return t['tf2_msgs/msg/TFMessage'](transforms=[ts])

    def imu(self, t_s, q, w_body, acc_body):
        cov = np.zeros(9)
        return self.t['sensor_msgs/msg/Imu'](
            header=self.header(t_s, IMU_FRAME), orientation=self.quat(q),
            orientation_covariance=cov, angular_velocity=self.vec(w_body),
            angular_velocity_covariance=cov, linear_acceleration=self.vec(acc_body),
            linear_acceleration_covariance=cov)

    def image(self, t_s, rgb):
        h, w = rgb.shape[:2]
        return self.t['sensor_msgs/msg/Image'](
            header=self.header(t_s, CAMERA_FRAME), height=h, width=w, encoding='rgb8',
            is_bigendian=0, step=w * 3,
            data=np.frombuffer(np.ascontiguousarray(rgb).tobytes(), dtype=np.uint8))

    def camera_info(self, t_s, w, h, hfov):
        k, r, p = camera_info_matrices(w, h, hfov)
        t = self.t
        return t['sensor_msgs/msg/CameraInfo'](
            header=self.header(t_s, CAMERA_FRAME), height=h, width=w,
            distortion_model='plumb_bob', d=np.zeros(5), k=np.array(k), r=np.array(r),
            p=np.array(p), binning_x=0, binning_y=0,
            roi=t['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0,
                                                      width=0, do_rectify=False))


def _indices(t, rate_hz):
    """Sample indices at about rate_hz (every k-th sample)."""
    if t.size < 2:
        return np.arange(t.size)
    dt = float(t[1] - t[0])
    every = max(1, int(round(1.0 / (rate_hz * dt))))
    return np.arange(0, t.size, every)


def write_bag(result, path, namespace='snake'):
    """
    Write result (an EpisodeResult) as a rosbag2 MCAP directory at path; returns topics.

    Raises rosbags.rosbag2.WriterError if path exists.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    m = _Msgs(store)
    s = result.series
    sp = result.sim_params
    t = s['t']
    ns = '/' + namespace.strip('/') + '/' if namespace.strip('/') else '/'
    topics = {
        'joint_commands': 'sensor_msgs/msg/JointState',
        'joint_states': 'sensor_msgs/msg/JointState',
        'odom': 'nav_msgs/msg/Odometry',
        'head/imu': 'sensor_msgs/msg/Imu',
        'gait/state': 'sensor_msgs/msg/JointState',
        'head_camera/image_raw': 'sensor_msgs/msg/Image',
        'head_camera/camera_info': 'sensor_msgs/msg/CameraInfo',
    }
    full = {k: ns + k for k in topics}
    full['tf'] = '/tf'
    topics['tf'] = 'tf2_msgs/msg/TFMessage'
    if result.frames is None:
        for k in ('head_camera/image_raw', 'head_camera/camera_info'):
            del topics[k]
    writer = _open_writer(path)
    writer.open()
    try:
        conns = {k: writer.add_connection(full[k], typ, typestore=store)
                 for k, typ in topics.items()}
        events: list = []   # (time ns, order, key, message)

        def put(key, t_s, msg):
            events.append((int(round(t_s * 1e9)), len(events), key, msg))

        names = result.joint_names
        for i in _indices(t, STATE_RATE_HZ):
            ti = float(t[i])
            put('joint_commands', ti, m.joint_state(ti, names, s['joint_targets'][i],
                                                    s['joint_target_vel'][i]))
            put('joint_states', ti, m.joint_state(ti, names, s['joint_positions'][i],
                                                  s['joint_velocities'][i]))
            put('odom', ti, m.odom(ti, s['head_xyz'][i], s['head_quat'][i], s['head_vel'][i],
                                   s['head_angvel'][i]))
            put('tf', ti, m.tf(ti, s['head_xyz'][i], s['head_quat'][i]))
            put('gait/state', ti, m.joint_state(
                ti, GAIT_STATE_NAMES, [s['omega'][i], s['alpha'][i], s['gamma'][i],
                                       s['phase'][i] % (2.0 * math.pi), s['correction'][i]]))
        for i in _indices(t, IMU_RATE_HZ):
            ti = float(t[i])
            put('head/imu', ti, m.imu(ti, s['head_quat'][i], s['imu_angvel'][i],
                                      s['imu_acc'][i]))
        if result.frames is not None:
            for frame, ti in zip(result.frames, result.frame_times):
                put('head_camera/image_raw', float(ti), m.image(float(ti), frame))
                put('head_camera/camera_info', float(ti), m.camera_info(
                    float(ti), sp.camera_width_px, sp.camera_height_px, sp.camera_hfov_rad))
        events.sort(key=lambda e: (e[0], e[1]))
        for stamp, _order, key, msg in events:
            writer.write(conns[key], stamp, store.serialize_cdr(msg, topics[key]))
    finally:
        writer.close()
    return {full[k]: v for k, v in topics.items()}
