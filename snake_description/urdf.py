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
The snake's URDF, generated from parameters (pure Python: no pybullet, no rclpy).

One URDF serves PyBullet, robot_state_publisher and RViz. The tree, head to tail:

    base_link     (the root: no inertia, as KDL wants; at the head's centre)
      base_joint    (fixed, identity)
    segment_1     (the head; its frame at the segment's centre)
      joint_1_yaw   (axis 0 0 -1, at the joint, spacing/2 behind the head's centre)
        joint_1_link  (a small servo-horn link between the two axes)
          joint_1_pitch (axis 0 -1 0, same point)
            segment_2     (its frame at joint 1; its box centred spacing/2 behind it)
              joint_2_yaw ...

The axes carry the sign convention of snake_common.joints: a positive joint angle turns the
part in front of the joint (the parent) relative to the part behind it (the child)
positively about z (yaw: front turns left) or y (pitch: front tips down); the child turns
the other way relative to the parent, hence the negative axes.

The ROS version adds sensor frames fixed to the head: head_imu_link, head_camera_link
(x forward) and head_camera_optical_frame (z forward, x right, y down, REP-103 optical).
PyBullet's version (root_link=False) has no base_link: PyBullet takes the first link as the
free-floating base, and a massless one would be fixed to the world, so the head is its base.
"""

import math
from xml.sax.saxutils import quoteattr

from snake_common.body import BodyGeometry
from snake_common.joints import check_n_segments, joint_names
from snake_common.joints import pitch_name, yaw_name

# The camera sits at the front of the head, a little above its centre line.
CAMERA_FORWARD_FRACTION = 0.5   # of the segment length, from the head's centre
CAMERA_HEIGHT_FRACTION = 0.5    # of the segment height, above the head's centre
HORN_MASS_KG = 0.005            # the link between a joint's yaw and pitch axes
WHEEL_RADIUS_M = 0.02           # visual only: the passive wheels are a force model


ROOT_LINK = 'base_link'          # the inertia-free root, at the head's centre


def segment_link(k):
    """Return the URDF link name of segment k (1-based; segment 1 is the head)."""
    return f'segment_{k}'


def horn_link(k):
    """Return the name of the small link between joint k's yaw and pitch axes."""
    return f'joint_{k}_link'


def camera_offset(segment_length_m=0.10, segment_height_m=0.05):
    """Return (x, z) of the head camera in the head's frame, m."""
    return (CAMERA_FORWARD_FRACTION * segment_length_m,
            CAMERA_HEIGHT_FRACTION * segment_height_m)


def _box_inertia(m, lx, ly, lz):
    return (m * (ly * ly + lz * lz) / 12.0, m * (lx * lx + lz * lz) / 12.0,
            m * (lx * lx + ly * ly) / 12.0)


def _f(x):
    return f'{x:.6g}'


def _inertial(m, ixx, iyy, izz, x=0.0):
    return (f'    <inertial>\n'
            f'      <origin xyz="{_f(x)} 0 0" rpy="0 0 0"/>\n'
            f'      <mass value="{_f(m)}"/>\n'
            f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" '
            f'izz="{_f(izz)}"/>\n'
            f'    </inertial>\n')


_BODY = BodyGeometry()     # the defaults: one statement of the body (snake_common.body)


def build_urdf(n_segments=_BODY.n_segments, spacing_m=_BODY.spacing_m,
               segment_length_m=_BODY.segment_length_m, segment_width_m=_BODY.segment_width_m,
               segment_height_m=_BODY.segment_height_m, segment_mass_kg=_BODY.segment_mass_kg,
               joint_limit_rad=_BODY.joint_limit_rad,
               servo_max_torque_n_m=_BODY.servo_max_torque_n_m,
               servo_max_speed_rad_s=_BODY.servo_max_speed_rad_s,
               sensor_frames=True, wheel_visuals=True, name='snake', root_link=True,
               ros2_control=None,
               ros2_control_topics=('/snake/joint_commands', '/snake/joint_states')):
    """
    Return the URDF (a string) of an n-segment snake with a yaw and a pitch axis per joint.

    The body's arguments are snake_common.body.BodyGeometry's fields, with its defaults and
    ranges: lengths in m, mass in kg, the joint limit in rad (symmetric), the servo's torque
    and speed limits in N m and rad/s (written as the joints' effort and velocity limits).
    sensor_frames adds the head's camera and IMU frames (the ROS description);
    wheel_visuals draws a wheel under each segment; root_link adds the inertia-free base_link
    (robot_state_publisher's KDL wants a root without inertia; PyBullet leaves it out).
    ros2_control (None, or a key of ROS2_CONTROL_HARDWARE) adds a <ros2_control> block for
    every joint (ros2_control_block); ros2_control_topics are the (commands, states) topics
    of the topic-based hardware.
    Raises ValueError naming a bad argument.
    """
    n = check_n_segments(n_segments)
    body = BodyGeometry(n, spacing_m, segment_length_m, segment_width_m, segment_height_m,
                        segment_mass_kg, joint_limit_rad, servo_max_speed_rad_s,
                        servo_max_torque_n_m)
    spacing, length = body.spacing_m, body.segment_length_m
    width, height, mass = body.segment_width_m, body.segment_height_m, body.segment_mass_kg
    limit, effort = body.joint_limit_rad, body.servo_max_torque_n_m
    speed = body.servo_max_speed_rad_s

    ixx, iyy, izz = _box_inertia(mass, length, width, height)
    horn_i = HORN_MASS_KG * 0.01 ** 2 / 6.0
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(name)}>\n',
             '  <material name="head"><color rgba="0.85 0.25 0.2 1"/></material>\n',
             '  <material name="body"><color rgba="0.2 0.45 0.8 1"/></material>\n',
             '  <material name="wheel"><color rgba="0.1 0.1 0.1 1"/></material>\n']

    def segment(k, x):
        material = 'head' if k == 1 else 'body'
        box = f'<box size="{_f(length)} {_f(width)} {_f(height)}"/>'
        text = (f'  <link name="{segment_link(k)}">\n'
                + _inertial(mass, ixx, iyy, izz, x)
                + f'    <visual>\n      <origin xyz="{_f(x)} 0 0" rpy="0 0 0"/>\n'
                  f'      <geometry>{box}</geometry>\n'
                  f'      <material name="{material}"/>\n    </visual>\n'
                + f'    <collision>\n      <origin xyz="{_f(x)} 0 0" rpy="0 0 0"/>\n'
                  f'      <geometry>{box}</geometry>\n    </collision>\n')
        if wheel_visuals:
            wz = -height / 2.0 + WHEEL_RADIUS_M * 0.5
            text += (f'    <visual>\n      <origin xyz="{_f(x)} 0 {_f(wz)}" '
                     f'rpy="{_f(math.pi / 2.0)} 0 0"/>\n'
                     f'      <geometry><cylinder radius="{_f(WHEEL_RADIUS_M)}" '
                     f'length="{_f(width * 1.1)}"/></geometry>\n'
                     f'      <material name="wheel"/>\n    </visual>\n')
        return text + '  </link>\n'

    def joint(jname, parent, child, x, axis):
        return (f'  <joint name="{jname}" type="revolute">\n'
                f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
                f'    <origin xyz="{_f(x)} 0 0" rpy="0 0 0"/>\n'
                f'    <axis xyz="{axis}"/>\n'
                f'    <limit lower="{_f(-limit)}" upper="{_f(limit)}" effort="{_f(effort)}" '
                f'velocity="{_f(speed)}"/>\n'
                f'    <dynamics damping="0" friction="0"/>\n'
                f'  </joint>\n')

    if root_link:
        parts.append(f'  <link name="{ROOT_LINK}"/>\n'
                     '  <joint name="base_joint" type="fixed">\n'
                     f'    <parent link="{ROOT_LINK}"/>\n'
                     f'    <child link="{segment_link(1)}"/>\n'
                     '    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n')
    parts.append(segment(1, 0.0))
    for k in range(1, n):
        # From the parent's frame to joint k: the head's frame is at its centre, the
        # others' at their front joint.
        x_joint = -spacing / 2.0 if k == 1 else -spacing
        parts.append(joint(yaw_name(k), segment_link(k), horn_link(k), x_joint, '0 0 -1'))
        parts.append(f'  <link name="{horn_link(k)}">\n'
                     + _inertial(HORN_MASS_KG, horn_i, horn_i, horn_i) + '  </link>\n')
        parts.append(joint(pitch_name(k), horn_link(k), segment_link(k + 1), 0.0, '0 -1 0'))
        parts.append(segment(k + 1, -spacing / 2.0))

    if sensor_frames:
        cx, cz = camera_offset(length, height)
        head = segment_link(1)
        parts.append(
            '  <link name="head_imu_link"/>\n'
            '  <joint name="head_imu_joint" type="fixed">\n'
            f'    <parent link="{head}"/>\n    <child link="head_imu_link"/>\n'
            '    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n'
            '  <link name="head_camera_link"/>\n'
            '  <joint name="head_camera_joint" type="fixed">\n'
            f'    <parent link="{head}"/>\n    <child link="head_camera_link"/>\n'
            f'    <origin xyz="{_f(cx)} 0 {_f(cz)}" rpy="0 0 0"/>\n  </joint>\n'
            '  <link name="head_camera_optical_frame"/>\n'
            '  <joint name="head_camera_optical_joint" type="fixed">\n'
            '    <parent link="head_camera_link"/>\n'
            '    <child link="head_camera_optical_frame"/>\n'
            f'    <origin xyz="0 0 0" rpy="{_f(-math.pi / 2.0)} 0 {_f(-math.pi / 2.0)}"/>\n'
            '  </joint>\n')
    if ros2_control is not None:
        # The gait's order (every yaw, then every pitch): controller_joints' default.
        joints = joint_names(n)
        parts.append(ros2_control_block(name, joints, ros2_control, limit, speed,
                                        ros2_control_topics))
    parts.append('</robot>\n')
    return ''.join(parts)


# The hardware a <ros2_control> block can name: key -> (plugin, takes the two topics).
ROS2_CONTROL_HARDWARE = {
    # topic_based_ros2_control 0.3.0 (the bench's ros2_control layer): commands out as
    # sensor_msgs/JointState on joint_commands_topic, state in from joint_states_topic.
    'topic': ('topic_based_ros2_control/TopicBasedSystem', True),
    # Its released successor on a stock Jazzy (ros-jazzy-joint-state-topic-hardware-interface,
    # ros-controls/topic_based_hardware_interfaces): the same two parameters.
    'joint_state_topic': ('joint_state_topic_hardware_interface/JointStateTopicSystem', True),
    # hardware_interface's mock: follows its commands perfectly (no robot, no simulation).
    'mock': ('mock_components/GenericSystem', False),
}


def ros2_control_block(name, joints, hardware, limit_rad, speed_rad_s,
                       topics=('/snake/joint_commands', '/snake/joint_states')):
    """
    Return a <ros2_control> system block for joints (names, in this order).

    hardware: a key of ROS2_CONTROL_HARDWARE. Every joint gets position and velocity command
    interfaces (the velocity goes out with the position, so a follower can extrapolate between
    commands as on joint_commands) with the URDF's limits (+-limit_rad, +-speed_rad_s), and
    position and velocity state interfaces starting at 0. topics: (commands, states), absolute
    names, for the topic-based hardware. Raises ValueError for an unknown hardware.
    """
    if hardware not in ROS2_CONTROL_HARDWARE:
        raise ValueError(f'ros2_control = {hardware!r} is not a known hardware (known: '
                         f'{", ".join(sorted(ROS2_CONTROL_HARDWARE))})')
    plugin, topic_based = ROS2_CONTROL_HARDWARE[hardware]
    text = (f'  <ros2_control name={quoteattr(name)} type="system">\n'
            f'    <hardware>\n      <plugin>{plugin}</plugin>\n')
    if topic_based:
        commands, states = topics
        text += (f'      <param name="joint_commands_topic">{commands}</param>\n'
                 f'      <param name="joint_states_topic">{states}</param>\n')
    else:
        text += '      <param name="calculate_dynamics">false</param>\n'
    text += '    </hardware>\n'
    for jname in joints:
        text += (f'    <joint name="{jname}">\n'
                 f'      <command_interface name="position">\n'
                 f'        <param name="min">{_f(-limit_rad)}</param>\n'
                 f'        <param name="max">{_f(limit_rad)}</param>\n'
                 f'      </command_interface>\n'
                 f'      <command_interface name="velocity">\n'
                 f'        <param name="min">{_f(-speed_rad_s)}</param>\n'
                 f'        <param name="max">{_f(speed_rad_s)}</param>\n'
                 f'      </command_interface>\n'
                 f'      <state_interface name="position">\n'
                 f'        <param name="initial_value">0.0</param>\n'
                 f'      </state_interface>\n'
                 f'      <state_interface name="velocity"/>\n'
                 f'    </joint>\n')
    return text + '  </ros2_control>\n'
