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
import typing

STREAM_TICKS = 2        # the streamed segment's points lie this many gait ticks apart
STREAM_HORIZON_S = 1.0  # and reach this far (s) past the tick (see stream_segment)
RESUME_DELAY_S = 0.2    # a resumed stream holds where the joints are this long (s), then
#                         fades into the gait (Fade)


class Fade(typing.NamedTuple):
    """
    The stream's way back into the gait after its controller was switched out (resuming).

    hold (rad, one per joint in the stream's order): where the joints are, which the
    controller holds on activation. Until start_s (s, node clock) the stream is hold; then it
    moves from hold to the gait over duration_s along a smoothstep weight (no speed at either
    end), hold + (gait - hold) w. The plan is fixed in time when the resume begins, so every
    segment describes the same motion: a controller that takes a segment late (a loaded
    machine) finds it where the last one had it, never a step (docs/ros2_control.md).
    """

    hold: tuple[float, ...]
    start_s: float
    duration_s: float

    def weight(self, t_s):
        """Return (w, dw/dt) at t_s (s, node clock): 0 before start_s, 1 once faded in."""
        x = (t_s - self.start_s) / self.duration_s
        if x <= 0.0:
            return 0.0, 0.0
        if x >= 1.0:
            return 1.0, 0.0
        return x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x) / self.duration_s

    def apply(self, t_s, positions, velocities):
        """Return (positions, velocities) of the stream at t_s, the gait's at t_s given."""
        w, dw = self.weight(t_s)
        return ([h + (p - h) * w for h, p in zip(self.hold, positions)],
                [v * w + (p - h) * dw for h, p, v in zip(self.hold, positions, velocities)])

    def done(self, t_s):
        """Return True once the stream is the gait's again (t_s past the fade)."""
        return t_s >= self.start_s + self.duration_s


def resume_fade(hold, now_s, limit_rad, max_speed_rad_s):
    """
    Return the Fade for a stream that resumes at now_s (s) with the joints at hold (rad).

    It holds for RESUME_DELAY_S, then fades in over a time long enough that the fade itself
    moves no joint faster than half of max_speed_rad_s, wherever the gait's pose is within
    +-limit_rad (the smoothstep's steepest slope is 1.5 / duration).
    """
    reach = max(abs(float(h)) for h in hold) + float(limit_rad)
    duration_s = max(0.2, 3.0 * reach / float(max_speed_rad_s))
    return Fade(tuple(float(h) for h in hold), now_s + RESUME_DELAY_S, duration_s)


def forward_step(previous, positions, velocities, max_speed_rad_s, period_s):
    """
    Return (positions, velocities) of a forward command no faster than the servo from the last.

    A forward controller holds the newest command until the next: after a tick that came
    late (gait_node starved by a loaded machine; controller_manager runs at real-time
    priority and is not), the gait's new pose would be one step away, faster than the servo.
    Here each command moves no joint further from previous than max_speed_rad_s x period_s
    (the servo in one gait tick), and the stream catches up with the gait over the next
    ticks; a joint so held gets the servo's speed toward the gait as its velocity.
    previous: the last command sent (None: the first one, sent as it is).
    """
    if previous is None:
        return list(positions), list(velocities)
    max_step = max_speed_rad_s * period_s
    out_p, out_v = [], []
    for p, v, q in zip(positions, velocities, previous):
        step = p - q
        if abs(step) > max_step:
            out_p.append(q + math.copysign(max_step, step))
            out_v.append(math.copysign(max_speed_rad_s, step))
        else:
            out_p.append(p)
            out_v.append(v)
    return out_p, out_v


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
                   max_speed_rad_s=math.inf, tick_s=0.0, fade=None, omega_rad_s=0.0):
    """
    Return the points [(t s, positions, velocities)] of one tick's streamed trajectory segment.

    The first (t = 0) is the tick's targets at the tick; the others every STREAM_TICKS periods
    (s) on, to STREAM_HORIZON_S, the joints moved along their velocities (rad/s) and
    accelerations (rad/s^2, from the last two ticks; None: -omega^2 positions, the wave
    about 0, a straight line where omega is 0) as a joint of the gait's wave moves: an
    oscillation at the gait's omega_rad_s (p + v sin(w t) / w + a (1 - cos(w t)) / w^2; where
    omega is 0 the parabola p + v t + a t^2 / 2, the same to second order in t). A
    joint_trajectory_controller that samples the segment (cubics through the points and
    their velocities) at its own update sends the gait's target for that update, not a
    tick-old one, as the robot's actuation chain extrapolates a command. The segment reaches
    far ahead because the controller refuses a segment that ends before it arrives and holds
    the last point of the one before: a tick late by more than the segment's reach (a
    loaded machine) would freeze the joints, and the next segment would jump them to where
    the gait has gone meanwhile; along the wave, a stalled stream leaves them where the gait
    goes. Where the curve would leave +-limit_rad a point stops at the limit with velocity
    0. No velocity and no move from the first point is faster than max_speed_rad_s (the
    servo's). fade (a Fade, resuming; tick_s is the tick's time on its clock) takes every
    point from the joints' hold into the gait as planned.
    """
    vmax = float(max_speed_rad_s)
    w = abs(float(omega_rad_s))
    # Without the last two ticks' curvature: the wave's about 0 (a straight gait's).
    acc = ([-w * w * float(p) for p in positions] if accelerations is None
           else accelerations)
    step_s = STREAM_TICKS * period_s
    n = max(1, int(math.ceil(STREAM_HORIZON_S / step_s - 1e-9)))
    now_v = [max(-vmax, min(vmax, float(v))) for v in velocities]
    points = []
    for k in range(n + 1):
        t = k * step_s
        if w * t > 1e-6:
            # Along the oscillation: sin(w t) / w, (1 - cos(w t)) / w^2 and their rates.
            s_t, c_t = math.sin(w * t) / w, (1.0 - math.cos(w * t)) / (w * w)
            ds_t, dc_t = math.cos(w * t), math.sin(w * t) / w
        else:
            s_t, c_t, ds_t, dc_t = t, 0.5 * t * t, 1.0, t
        pos, vel = [], []
        for p, v, a in zip(positions, now_v, acc):
            p = float(p)
            q = p + v * s_t + float(a) * c_t
            qv = max(-vmax, min(vmax, v * ds_t + float(a) * dc_t))
            reach = vmax * t
            if abs(q - p) > reach:
                q = p + math.copysign(reach, q - p)
            if abs(q) > limit_rad:
                q, qv = max(-limit_rad, min(limit_rad, q)), 0.0
            pos.append(q)
            vel.append(qv)
        if fade is not None:
            pos, vel = fade.apply(tick_s + t, pos, vel)
            vel = [max(-vmax, min(vmax, v)) for v in vel]
        points.append((t, pos, vel))
    return points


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
