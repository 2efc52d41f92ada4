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
sim_node's messages (and robot_state_publisher's TF), built once for rclpy and rosbags.

The builders of snake_gait.messages, for what sim_node publishes: joint_states, odom and
body/odom, TF, head/imu, the camera. sim_node calls them with rclpy's classes, the bag
writer (snake_sim.replay.bag) with rosbags', so a bag holds what the node would publish. No
rclpy and no rosbags imported here: a ROS user without rosbags still runs sim_node.
"""

import math
import typing

import numpy as np

from snake_common import quaternion
from snake_description.urdf import ROOT_LINK
from snake_gait.messages import floats, header, joint_state
from snake_sim.physics.sim import camera_intrinsics

ODOM_FRAME = 'odom'
BASE_FRAME = ROOT_LINK                 # base_link: the URDF's root, at the head's centre
BODY_FRAME = 'virtual_chassis'
IMU_FRAME = 'head_imu_link'
CAMERA_FRAME = 'head_camera_optical_frame'
# Odometry covariances (row-major 6x6, x y z roll pitch yaw). The simulation's odometry is
# its ground truth, exact to float rounding: a tiny variance, not 0 (0 reads as "unknown"
# to some filters). body/odom carries no angular velocity (it is left 0): its variance is
# huge, so that no filter trusts that 0.
GROUND_TRUTH_VARIANCE = 1e-9
UNKNOWN_VARIANCE = 1e6


def camera_info_matrices(width_px, height_px, hfov_rad):
    """Return (k, r, p) of the head camera as flat lists (row-major 3x3, 3x3, 3x4)."""
    fx, fy, cx, cy = camera_intrinsics(width_px, height_px, hfov_rad)
    k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return k, r, p


def odometry_covariance(angular_known=True):
    """Return a 6x6 row-major covariance: ground truth, angular part unknown if asked."""
    cov = [0.0] * 36
    for i in range(6):
        cov[7 * i] = GROUND_TRUTH_VARIANCE if i < 3 or angular_known else UNKNOWN_VARIANCE
    return cov


def _vector3(t, v):
    return t('geometry_msgs/msg/Vector3')(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _quat(t, q):
    return t('geometry_msgs/msg/Quaternion')(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                             w=float(q[3]))


def odometry(t, stamp_ns, child, pos, quat, v_world, w_world, angular_known=True):
    """Return a nav_msgs/Odometry in odom (twist in the child frame, from world vectors)."""
    r = quaternion.matrix(quat)
    pose = t('geometry_msgs/msg/Pose')(
        position=t('geometry_msgs/msg/Point')(x=float(pos[0]), y=float(pos[1]),
                                              z=float(pos[2])),
        orientation=_quat(t, quat))
    twist = t('geometry_msgs/msg/Twist')(
        linear=_vector3(t, r.T @ np.asarray(v_world, dtype=float)),
        angular=_vector3(t, r.T @ np.asarray(w_world, dtype=float)))
    return t('nav_msgs/msg/Odometry')(
        header=header(t, stamp_ns, ODOM_FRAME), child_frame_id=child,
        pose=t('geometry_msgs/msg/PoseWithCovariance')(
            pose=pose, covariance=floats(odometry_covariance(True))),
        twist=t('geometry_msgs/msg/TwistWithCovariance')(
            twist=twist, covariance=floats(odometry_covariance(angular_known))))


def body_pose(centres, head_quat):
    """Return (xyz, quat) in odom of the virtual chassis of the segment centres (world)."""
    from snake_description.kinematics import virtual_chassis
    up = quaternion.matrix(head_quat)[:, 2]
    origin, r = virtual_chassis(centres, up)
    return origin, quaternion.from_matrix(r)


def transform(t, stamp_ns, parent, child, xyz, quat):
    """Return a geometry_msgs/TransformStamped parent -> child."""
    return t('geometry_msgs/msg/TransformStamped')(
        header=header(t, stamp_ns, parent), child_frame_id=child,
        transform=t('geometry_msgs/msg/Transform')(translation=_vector3(t, xyz),
                                                   rotation=_quat(t, quat)))


def tf_message(t, stamp_ns, transforms):
    """Return a tf2_msgs/TFMessage of (parent, child, xyz, quat) tuples, all at stamp_ns."""
    return t('tf2_msgs/msg/TFMessage')(
        transforms=[transform(t, stamp_ns, *tr) for tr in transforms])


def imu(t, stamp_ns, sample, orientation_covariance, angular_velocity_covariance):
    """
    Return head/imu's sensor_msgs/Imu of an ImuSample (snake_sim.physics.sensors).

    No orientation (sample.orientation None): zeros, with orientation_covariance[0] = -1 as
    the model gives it. No accelerometer covariance is known: zeros.
    """
    q = sample.orientation if sample.orientation is not None else (0.0, 0.0, 0.0, 0.0)
    return t('sensor_msgs/msg/Imu')(
        header=header(t, stamp_ns, IMU_FRAME), orientation=_quat(t, q),
        orientation_covariance=floats(orientation_covariance),
        angular_velocity=_vector3(t, sample.angular_velocity),
        angular_velocity_covariance=floats(angular_velocity_covariance),
        linear_acceleration=_vector3(t, sample.linear_acceleration),
        linear_acceleration_covariance=floats([0.0] * 9))


def image(t, stamp_ns, rgb):
    """Return head_camera/image_raw's sensor_msgs/Image (rgb8) of an (H, W, 3) uint8 array."""
    h, w = rgb.shape[:2]
    return t('sensor_msgs/msg/Image')(
        header=header(t, stamp_ns, CAMERA_FRAME), height=int(h), width=int(w),
        encoding='rgb8', is_bigendian=0, step=int(w) * 3,
        data=t.uint8s(np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()))


def camera_info(t, stamp_ns, width_px, height_px, hfov_rad):
    """Return head_camera/camera_info's sensor_msgs/CameraInfo (no distortion)."""
    k, r, p = camera_info_matrices(width_px, height_px, hfov_rad)
    return t('sensor_msgs/msg/CameraInfo')(
        header=header(t, stamp_ns, CAMERA_FRAME), height=int(height_px), width=int(width_px),
        distortion_model='plumb_bob', d=floats([0.0] * 5), k=floats(k), r=floats(r),
        p=floats(p), binning_x=0, binning_y=0,
        roi=t('sensor_msgs/msg/RegionOfInterest')(x_offset=0, y_offset=0, height=0, width=0,
                                                  do_rectify=False))


def string(t, text):
    """Return a std_msgs/String (robot_description)."""
    return t('std_msgs/msg/String')(data=text)


def stamp_ns(t_s):
    """Return the integer nanoseconds of t_s (s)."""
    return int(round(t_s * 1e9)) if math.isfinite(t_s) else 0


class StateSample(typing.NamedTuple):
    """What sim_node's state messages are made of, taken from a SnakeSim at one instant."""

    joint_names: tuple
    joint_positions: np.ndarray      # rad
    joint_velocities: np.ndarray     # rad/s
    joint_efforts: np.ndarray        # N m
    head_position: np.ndarray        # m, world (odom)
    head_quaternion: np.ndarray      # xyzw, world
    head_linear_velocity: np.ndarray   # m/s, world
    head_angular_velocity: np.ndarray  # rad/s, world
    segment_positions: np.ndarray    # n x 3, m, world: the segments' centres
    com_velocity: np.ndarray         # m/s, world

    @classmethod
    def of(cls, sim):
        """Return the sample of the SnakeSim sim now (copies)."""
        return cls(tuple(sim.joint_names), np.array(sim.joint_positions),
                   np.array(sim.joint_velocities), np.array(sim.joint_efforts),
                   np.array(sim.head_position), np.array(sim.head_quaternion),
                   np.array(sim.head_linear_velocity), np.array(sim.head_angular_velocity),
                   np.array(sim.segment_positions), np.array(sim.com_velocity))


def state_messages(t, stamp_ns, state):
    """
    Return sim_node's (joint_states, odom, body/odom) of the StateSample state (Types t).

    odom is the head's true pose; body/odom the virtual chassis of the segments' true
    centres (snake_description.kinematics), with the centre of mass's velocity.
    """
    js = joint_state_msg(t, stamp_ns, state)
    odom = odometry(t, stamp_ns, BASE_FRAME, state.head_position, state.head_quaternion,
                    state.head_linear_velocity, state.head_angular_velocity)
    xyz, q = body_pose(state.segment_positions, state.head_quaternion)
    body = odometry(t, stamp_ns, BODY_FRAME, xyz, q, state.com_velocity, np.zeros(3),
                    angular_known=False)
    return js, odom, body


def joint_state_msg(t, stamp_ns, state):
    """Return sim_node's joint_states of the StateSample state."""
    return joint_state(t, stamp_ns, state.joint_names, state.joint_positions,
                       state.joint_velocities, state.joint_efforts)


def tf_transforms(t, stamp_ns, state, chain):
    """
    Return sim_node's TF (TransformStamped): odom -> base_link, base_link -> virtual_chassis.

    The first is the head's true pose; the second comes from the measured joint angles
    through the URDF's kinematics (chain: a snake_description.kinematics.Chain), as the
    robot can compute it from its own joint_states.
    """
    head = transform(t, stamp_ns, ODOM_FRAME, BASE_FRAME, state.head_position,
                     state.head_quaternion)
    xyz, q = chain.virtual_chassis(dict(zip(state.joint_names, state.joint_positions)))
    return [head, transform(t, stamp_ns, BASE_FRAME, BODY_FRAME, xyz, q)]


def imu_message(t, stamp_ns, sample, model):
    """Return head/imu of the ImuSample sample, with model's (an ImuModel) covariances."""
    return imu(t, stamp_ns, sample, model.orientation_covariance(sample.t_s),
               model.angular_velocity_covariance(sample.t_s))


def camera_messages(t, stamp_ns, rgb, sim_params):
    """Return (image_raw, camera_info) of the head camera's rgb frame."""
    sp = sim_params
    return (image(t, stamp_ns, rgb),
            camera_info(t, stamp_ns, sp.camera_width_px, sp.camera_height_px,
                        sp.camera_hfov_rad))


def ros_urdf(sim_params):
    """Return the ROS URDF (robot_description) of sim_params' snake."""
    from snake_common.body import body_values
    from snake_description.urdf import build_urdf
    return build_urdf(**body_values(sim_params))


def ros_chain(sim_params):
    """Return the kinematics (a snake_description.kinematics.Chain) of ros_urdf(sim_params)."""
    from snake_description.kinematics import Chain
    return Chain(ros_urdf(sim_params))
