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
gait_node's targets in the shapes ros2_control controllers take (pure, no rclpy).

forward_command_controller (e.g. position_controllers/JointGroupPositionController) takes
std_msgs/Float64MultiArray on <controller>/commands: one value per joint of its `joints`
parameter, in that order, no names. joint_trajectory_controller takes
trajectory_msgs/JointTrajectory on <controller>/joint_trajectory: joint names and points.
controller_order maps the gait's joints to the order the controller is configured with.
"""

import math

STREAM_TICKS = 2   # a streamed segment reaches this many gait ticks ahead


def controller_order(controller_joints, gait_joints):
    """
    Return the index into gait_joints of each name of controller_joints, in its order.

    Raises ValueError naming the parameter for an unknown or repeated name; an empty
    controller_joints means the gait's own order.
    """
    names = list(controller_joints) or list(gait_joints)
    index = {n: i for i, n in enumerate(gait_joints)}
    seen = set()
    out = []
    for name in names:
        if name not in index:
            raise ValueError(f'controller_joints: {name!r} is not a joint of this snake '
                             f'(joints: {", ".join(gait_joints)})')
        if name in seen:
            raise ValueError(f'controller_joints: {name!r} is listed twice')
        seen.add(name)
        out.append(index[name])
    return out


def reorder(values, order):
    """Return [values[i] for i in order] as floats."""
    return [float(values[i]) for i in order]


def stream_segment(positions, velocities, period_s, limit_rad, accelerations=None,
                   max_speed_rad_s=math.inf):
    """
    Return the two points (positions, velocities) of one tick's streamed trajectory segment.

    The first is the tick's targets at the tick; the second STREAM_TICKS periods (s) on, along
    the tick's velocities (rad/s) and accelerations (rad/s^2, from the last two ticks; None:
    a straight line), as the robot's actuation chain extrapolates a command: a
    joint_trajectory_controller that samples the segment (a cubic through the two points
    and their velocities, which holds a parabola exactly) at its own update sends the gait's
    target for that update, not a tick-old one. Where the curve would leave +-limit_rad the
    second point stops at the limit with velocity 0. No velocity and no move to the second
    point is faster than max_speed_rad_s (the servo's): where the gait's slew limit holds
    the positions back (resuming from where the joints are), the controller's curve between
    the points must not run ahead at the gait's own speed.
    """
    horizon_s = STREAM_TICKS * period_s
    acc = [0.0] * len(positions) if accelerations is None else accelerations
    ahead, ahead_v = [], []
    vmax = float(max_speed_rad_s)
    now_v = [max(-vmax, min(vmax, float(v))) for v in velocities]
    for p, v, a in zip(positions, now_v, acc):
        q = float(p) + (v + 0.5 * float(a) * horizon_s) * horizon_s
        w = max(-vmax, min(vmax, v + float(a) * horizon_s))
        reach = vmax * horizon_s
        if abs(q - float(p)) > reach:
            q = float(p) + math.copysign(reach, q - float(p))
        if abs(q) > limit_rad:
            q, w = max(-limit_rad, min(limit_rad, q)), 0.0
        ahead.append(q)
        ahead_v.append(w)
    return (list(map(float, positions)), now_v), (ahead, ahead_v)


def stream_error(tick_s, tick, sent_s, sent):
    """
    Return (delay s, RMS error rad) of one command sent at sent_s against the gait's stream.

    tick is the newest gait tick at or before sent_s ({joint: (position rad, velocity
    rad/s)}, stamped tick_s), sent the command's {joint: position rad}. The gait's target for
    sent_s is the tick moved along its velocities (as sim_node and driver_node follow a
    command); the delay is the least-squares d of sent = target at (sent_s - d) over the
    joints: a tick sent unchanged at an update is that long late. None where no joint moves.
    """
    num = den = sq = 0.0
    n = 0
    for name, p in sent.items():
        if name in tick:
            q, v = tick[name]
            e = q + v * (sent_s - tick_s) - p
            num, den, sq, n = num + e * v, den + v * v, sq + e * e, n + 1
    if den <= 1e-6:
        return None
    return num / den, math.sqrt(sq / n)
