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
SnakeSim: the PyBullet model of the snake, stepped at a fixed rate (no rclpy).

    sim = SnakeSim(SimParams(), client=None)     # None: a private DIRECT client
    sim.set_joint_targets(positions)             # rad, in snake_common.joints order
    sim.step()                                   # one physics step of params.dt_s
    sim.head_yaw, sim.joint_positions, sim.imu(), sim.render_camera(), ...

State accessors read a cache refreshed after every step, so reading them costs nothing.
Every PyBullet call goes through the injected client (a pybullet_utils BulletClient),
never the global connection. Traps avoided on purpose: no useMaximalCoordinates (it drops
the links in DIRECT mode); link indices come from getJointInfo, never guessed (a bad index
can crash getLinkStates); the default joint motors and link damping are overridden; the
URDF's joint limits are end stops that act in the step that reaches them (END_STOP_*).
"""

import contextlib
import math
import os
import sys
import tempfile
import typing

import numpy as np
import numpy.typing as npt

from snake_common import quaternion
from snake_common.body import body_values
from snake_common.joints import joint_names
from snake_description.urdf import build_urdf, camera_offset, segment_link
from snake_sim.physics import ground
from snake_sim.physics import scene
from snake_sim.physics.bullet import bullet_client, pybullet
from snake_sim.physics.params import GRAVITY_M_S2, SimParams
from snake_sim.physics.servo_model import OUTPUT_GAIN, profile as servo_profile
from snake_sim.physics.servo_model import ServoBank, ServoProfile

# End stops. The URDF's joint limit is the joint's mechanical end stop, and Bullet keeps it
# with a constraint (btMultiBodyJointLimitConstraint) whose rows join a step's solve only
# for a joint that is at or past its limit when the step starts. So a step that carries a
# joint through its stop is solved without the stop, and a servo holding a joint at its
# limit holds it a hair inside, where the stop is not in the solve either: the body's swing
# and its impacts on the ground in such a step took joints up to 0.12 rad past the limit
# (issue 20); and 10 solver iterations were too few to hold a joint already on its stop
# against an impact. A real stop acts the moment it is touched. So a step that moves a
# joint more than END_STOP_TOLERANCE_RAD through its stop is taken again from the state it
# started from (the same servo commands and wheel forces), with that joint's stop where
# the joint started (it stops there, out of its speed, as a hard stop stops it, up to one
# step's travel early) and at least END_STOP_SOLVER_ITERATIONS solver iterations (an
# impact is a stiff problem: at 100, joints on their stops still gave way by up to 7 mrad);
# again, with more joints' stops, until no joint goes through. No joint is put anywhere the
# dynamics did not take it, and a step that stays within the stops, a gait's, is computed
# as it always was (docs/simulation.md, End stops).
END_STOP_TOLERANCE_RAD = 1e-4
END_STOP_SOLVER_ITERATIONS = 300


def camera_intrinsics(width_px: int, height_px: int,
                      hfov_rad: float) -> tuple[float, float, float, float]:
    """
    Return (fx, fy, cx, cy) in px of a centred pinhole camera with square pixels.

    The principal point is the image centre in the ROS convention (pixel centres at integer
    coordinates): ((width - 1) / 2, (height - 1) / 2).
    """
    fx = (width_px / 2.0) / math.tan(hfov_rad / 2.0)
    return fx, fx, (width_px - 1) / 2.0, (height_px - 1) / 2.0


@contextlib.contextmanager
def _quiet_stdout() -> typing.Iterator[None]:
    # PyBullet's C code prints 'argv[0]=' and build banners to file descriptor 1 on connect;
    # keep them out of the programs' own output (and out of a CLI's piped report).
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError):
        yield
        return
    try:
        with open(os.devnull, 'w') as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class SnakeSim:
    """The simulated snake on its ground, with servos, wheels, sensors and a head camera."""

    def __init__(self, params: SimParams | None = None, client: typing.Any = None,
                 gui: bool = False, servo: ServoProfile | None = None) -> None:
        """
        Build the world in client (a BulletClient); None makes a private one.

        gui opens a window when the client is made here (DIRECT otherwise). The robot starts
        straight, at rest, at (start_x_m, start_y_m) facing start_heading_rad. servo: a
        hobby servo profile of one's own (a variant of snake_sim.physics.servo_model's, for
        experiments), in place of params.servo_profile.
        """
        self.params = params if params is not None else SimParams()
        self._servo_profile = servo
        self._owns_client = client is None
        if client is None:
            with _quiet_stdout():
                client = bullet_client.BulletClient(
                    connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        self.client = client
        self.joint_names = tuple(joint_names(self.params.n_segments))
        self.n_segments = self.params.n_segments
        self.step_count = 0
        self._build()

    # ---------------------------------------------------------------- set-up
    def _build(self) -> None:
        p = self.params
        c = self.client
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -GRAVITY_M_S2)
        c.setTimeStep(p.dt_s)
        c.setPhysicsEngineParameter(fixedTimeStep=p.dt_s, numSubSteps=0,
                                    numSolverIterations=p.solver_iterations,
                                    deterministicOverlappingPairs=1)
        start = (p.start_x_m, p.start_y_m, p.start_heading_rad)
        self.scene = scene.build_scene(c, p.objects, start)

        urdf = build_urdf(**body_values(p), sensor_frames=False, wheel_visuals=True,
                          root_link=False)
        self.rest_height_m = p.segment_height_m / 2.0
        with tempfile.TemporaryDirectory(prefix='snake_sim_') as tmp:
            path = os.path.join(tmp, 'snake.urdf')
            with open(path, 'w') as f:
                f.write(urdf)
            self.body = c.loadURDF(
                path, basePosition=(p.start_x_m, p.start_y_m, self.rest_height_m + 1e-4),
                baseOrientation=c.getQuaternionFromEuler((0.0, 0.0, p.start_heading_rad)),
                useMaximalCoordinates=False, useFixedBase=False,
                flags=pybullet.URDF_USE_INERTIA_FROM_FILE)

        by_joint, by_link = {}, {}
        for j in range(c.getNumJoints(self.body)):
            info = c.getJointInfo(self.body, j)
            by_joint[info[1].decode()] = j
            by_link[info[12].decode()] = j
        missing = [n for n in self.joint_names if n not in by_joint]
        if missing:
            raise RuntimeError(f'the generated URDF lacks joints {missing}')
        self._joint_idx = [by_joint[n] for n in self.joint_names]
        # Each joint's end stops as Bullet loaded them from the URDF (its limit to 6 digits).
        self._stops = [c.getJointInfo(self.body, j)[8:10] for j in self._joint_idx]
        # Link index of each segment: -1 is the base (the head).
        self._seg_links = [-1] + [by_link[segment_link(k)] for k in range(2, p.n_segments + 1)]

        friction = p.ground_friction if p.ground == 'isotropic' else 0.0
        for link in [-1] + list(range(c.getNumJoints(self.body))):
            c.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0, lateralFriction=friction,
                             spinningFriction=0.0, rollingFriction=0.0, restitution=0.0)
        masses = [c.getDynamicsInfo(self.body, link)[0]
                  for link in [-1] + list(range(c.getNumJoints(self.body)))]
        self.total_mass_kg = float(sum(masses))
        self._seg_mass = np.array([c.getDynamicsInfo(self.body, link)[0]
                                   for link in self._seg_links])
        self.wheel_load_n = self.total_mass_kg * GRAVITY_M_S2 / p.n_segments

        self._targets = np.zeros(len(self.joint_names))
        self._target_vel = np.zeros(len(self.joint_names))
        self._name_index = {n: i for i, n in enumerate(self.joint_names)}
        self._kp = p.servo_kp_per_s * p.dt_s
        self._motor_fn = c.setJointMotorControlArray
        self._init_servos()

        # Bound methods fetched once: BulletClient builds a partial per attribute access.
        self._step_fn = c.stepSimulation
        self._force_fn = c.applyExternalForce
        self._link_states_fn = c.getLinkStates
        self._joint_states_fn = c.getJointStates
        self._base_pose_fn = c.getBasePositionAndOrientation
        self._base_vel_fn = c.getBaseVelocity
        self._link_list = self._seg_links[1:]
        self._head_vel_prev = (0.0, 0.0, 0.0)
        self._refresh()
        self._head_acc = (0.0, 0.0, 0.0)

    def close(self) -> None:
        """Disconnect the client if this object made it."""
        if self._owns_client and self.client is not None:
            self.client.disconnect()
        self.client = None

    def __enter__(self) -> 'SnakeSim':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- servos
    def _init_servos(self) -> None:
        # setJointMotorControl2 once per joint: it replaces PyBullet's default (braking)
        # velocity motors, and it is the only call that sets the speed limit, which later
        # setJointMotorControlArray calls keep.
        p = self.params
        prof = self._servo_profile
        if prof is None and p.servo_profile != 'ideal':
            prof = servo_profile(p.servo_profile)
        # With a servo model, its no-load speed (its torque-speed line below it).
        top = p.servo_max_speed_rad_s if prof is None else prof.no_load_speed_rad_s
        for j in self._joint_idx:
            self.client.setJointMotorControl2(
                self.body, j, pybullet.POSITION_CONTROL, targetPosition=0.0,
                targetVelocity=0.0, force=p.servo_max_torque_n_m, positionGain=self._kp,
                velocityGain=1.0, maxVelocity=top)
        self._sent_pos = np.zeros(len(self._joint_idx))
        self._sent_vel = np.zeros(len(self._joint_idx))
        self._servos: ServoBank | None = None
        if prof is not None:
            # The hobby servo model commands each joint's motor every physics step.
            self._servos = ServoBank(prof, len(self._joint_idx))

    def _drive_servos(self) -> None:
        assert self._servos is not None
        q = [s[0] for s in self._js]
        qd = [s[1] for s in self._js]
        pos, vel, force = self._servos.command(self._targets, q, qd, self.params.dt_s)
        k = len(self._joint_idx)
        self._motor_fn(self.body, self._joint_idx, pybullet.POSITION_CONTROL,
                       targetPositions=pos.tolist(), targetVelocities=vel.tolist(),
                       forces=force.tolist(), positionGains=[OUTPUT_GAIN] * k,
                       velocityGains=[1.0] * k)

    def _send(self) -> None:
        p = self.params
        if self._servos is not None:
            return     # the servo model reads self._targets every physics step
        vel = self._target_vel if p.servo_velocity_feedforward else np.zeros_like(
            self._target_vel)
        if p.servo_deadband_rad > 0.0:
            # A servo ignores a target change smaller than its deadband (it keeps the old one).
            moved = np.abs(self._targets - self._sent_pos) >= p.servo_deadband_rad
        else:
            moved = self._targets != self._sent_pos
        changed = np.flatnonzero(moved | (vel != self._sent_vel))
        if changed.size == 0:
            return
        self._sent_pos[changed] = np.where(moved, self._targets, self._sent_pos)[changed]
        self._sent_vel[changed] = vel[changed]
        k = changed.size
        self._motor_fn(self.body, [self._joint_idx[i] for i in changed],
                       pybullet.POSITION_CONTROL, targetPositions=self._sent_pos[changed].tolist(),
                       targetVelocities=vel[changed].tolist(),
                       forces=[p.servo_max_torque_n_m] * k, positionGains=[self._kp] * k,
                       velocityGains=[1.0] * k)

    def set_joint_targets(self, positions: npt.ArrayLike, velocities: npt.ArrayLike | None = None,
                          names: typing.Sequence[str] | None = None) -> None:
        """
        Command the servos: positions (rad) and optional velocities (rad/s).

        In joint_names order, or for the given names (a subset; the others keep their
        target). Targets are clamped to the joint limit. Raises ValueError for a wrong
        length, an unknown name or a non-finite value; then nothing changes.
        """
        pos = np.asarray(positions, dtype=float).ravel()
        vel = None if velocities is None else np.asarray(velocities, dtype=float).ravel()
        if vel is not None and vel.size == 0:
            vel = None
        idx: slice | list[int]
        if names is None:
            idx = slice(None)
            count = len(self.joint_names)
        else:
            lookup = self._name_index
            unknown = [n for n in names if n not in lookup]
            if unknown:
                raise ValueError(f'unknown joint names {unknown}: expected any of '
                                 f'{self.joint_names[0]} .. {self.joint_names[-1]}')
            idx = [lookup[n] for n in names]
            count = len(idx)
        if pos.size != count or (vel is not None and vel.size != count):
            raise ValueError(f'joint targets: {pos.size} positions and '
                             f'{0 if vel is None else vel.size} velocities for {count} '
                             'joints')
        if not np.all(np.isfinite(pos)) or (vel is not None and not np.all(np.isfinite(vel))):
            raise ValueError('joint targets must be finite numbers (got NaN or inf)')
        lim = self.params.joint_limit_rad
        self._targets[idx] = np.clip(pos, -lim, lim)
        self._target_vel[idx] = 0.0 if vel is None else vel
        self._send()

    def set_servo_targets(self, positions: npt.ArrayLike) -> None:
        """
        Drive the servos from a board's outputs: rad in joint_names order, NaN = no pulse.

        A servo without pulses goes limp with the servo model; the ideal servo holds where
        it is. Targets are clamped to the joint limit.
        """
        pos = np.asarray(positions, dtype=float).ravel()
        if pos.size != len(self.joint_names):
            raise ValueError(f'servo targets: {pos.size} for {len(self.joint_names)} joints')
        if np.any(np.isinf(pos)):
            raise ValueError('servo targets must be finite numbers or NaN (no pulse)')
        lim = self.params.joint_limit_rad
        if self._servos is None:
            pos = np.where(np.isnan(pos), self.joint_positions, pos)
        self._targets[:] = np.clip(pos, -lim, lim)
        self._target_vel[:] = 0.0
        self._send()

    def hold_pose(self) -> None:
        """Command every servo to stay where it is now (what a servo does without commands)."""
        self.set_joint_targets(self.joint_positions.copy())

    @property
    def servo_positions(self) -> np.ndarray:
        """Return each servo's own position (the side of its play its loop sees), rad."""
        if self._servos is None:
            return self.joint_positions
        return self._servos.motor_rad.copy()

    @property
    def joint_targets(self) -> np.ndarray:
        """Return the servo targets in force, rad, in joint_names order (a copy)."""
        return self._targets.copy()

    # ---------------------------------------------------------------- stepping
    def step(self, n: int = 1) -> None:
        """Advance the simulation by n fixed steps of params.dt_s."""
        wheels = self.params.ground == 'wheels'
        stop_check = self.params.joint_limit_rad + END_STOP_TOLERANCE_RAD
        for _ in range(int(n)):
            if self._servos is not None:
                self._drive_servos()
            if wheels:
                self._apply_wheel_forces()
            self._step_fn()
            js = self._joint_states_fn(self.body, self._joint_idx)
            if max(abs(s[0]) for s in js) > stop_check:
                js = self._step_against_end_stops(js, wheels)
            self.step_count += 1
            self._refresh(js)

    def _step_against_end_stops(self, js: typing.Any, wheels: bool) -> typing.Any:
        # The step just taken moved joints through their end stops (module comment at
        # END_STOP_TOLERANCE_RAD): take it again from the state it started from (the cache,
        # not refreshed yet), with those joints' stops in the solve, until it moves none
        # through. Each pass adds at least one joint, so there are at most n_joints of them.
        lim = self.params.joint_limit_rad
        c, body = self.client, self.body
        q0 = [s[0] for s in self._js]
        stopped: set[int] = set()
        for _ in range(len(self._joint_idx)):
            through = [i for i, s in enumerate(js) if i not in stopped
                       and abs(s[0]) > lim + END_STOP_TOLERANCE_RAD and abs(s[0]) > abs(q0[i])]
            if not through:
                break
            if not stopped:
                c.setPhysicsEngineParameter(numSolverIterations=max(
                    self.params.solver_iterations, END_STOP_SOLVER_ITERATIONS))
            for i in through:
                # The stop where the joint starts the step (never beyond its own): Bullet's
                # row then holds the joint from going further out in this step, and only out.
                lower, upper = self._stops[i]
                at = min(max(q0[i], lower), upper)
                lower, upper = (lower, at) if js[i][0] > 0.0 else (at, upper)
                c.changeDynamics(body, self._joint_idx[i], jointLowerLimit=lower,
                                 jointUpperLimit=upper)
            stopped.update(through)
            # Every other body in the world is static (snake_sim.physics.scene): putting the
            # snake back where the step started puts the whole world back.
            c.resetBasePositionAndOrientation(body, self._pos[0], self._quat[0])
            c.resetBaseVelocity(body, self._vel[0], self._hw)
            c.resetJointStatesMultiDof(body, self._joint_idx, [[s[0]] for s in self._js],
                                       [[s[1]] for s in self._js])
            if wheels:
                self._apply_wheel_forces()     # the same forces: from the same state
            self._step_fn()
            js = self._joint_states_fn(body, self._joint_idx)
        if stopped:
            for i in stopped:
                lower, upper = self._stops[i]
                c.changeDynamics(body, self._joint_idx[i], jointLowerLimit=lower,
                                 jointUpperLimit=upper)
            c.setPhysicsEngineParameter(numSolverIterations=self.params.solver_iterations)
        return js

    def _apply_wheel_forces(self) -> None:
        # The hot path: plain floats (numpy costs more than it saves on nine wheels).
        p = self.params
        forces = ground.wheel_forces_list(
            self._pos, self._quat, self._vel, self.wheel_load_n, self.rest_height_m,
            p.wheel_lateral_damping_n_s_m, p.wheel_lateral_mu, p.wheel_rolling_mu,
            p.wheel_rolling_v0_m_s)
        body, fn, flag, pos = self.body, self._force_fn, pybullet.WORLD_FRAME, self._pos
        for k, link in enumerate(self._seg_links):
            f = forces[k]
            if f is not None:
                fn(body, link, f, pos[k], flag)

    def _refresh(self, js: typing.Any = None) -> None:
        # js: the joint states if the caller has just read them.
        body = self.body
        hp, hq = self._base_pose_fn(body)
        hv, hw = self._base_vel_fn(body)
        links = self._link_states_fn(body, self._link_list, computeLinkVelocity=1,
                                     computeForwardKinematics=1)
        self._pos = [hp] + [s[0] for s in links]
        self._quat = [hq] + [s[1] for s in links]
        self._vel = [hv] + [s[6] for s in links]
        self._hw = hw
        self._js = self._joint_states_fn(body, self._joint_idx) if js is None else js
        self._cache: dict[str, typing.Any] = {}
        self.time_s = self.step_count * self.params.dt_s
        prev = self._head_vel_prev
        inv_dt = self.params.physics_rate_hz
        self._head_acc = ((hv[0] - prev[0]) * inv_dt, (hv[1] - prev[1]) * inv_dt,
                          (hv[2] - prev[2]) * inv_dt)
        self._head_vel_prev = hv

    def _cached(self, key: str, make: typing.Callable[[], typing.Any]) -> typing.Any:
        value = self._cache.get(key)
        if value is None:
            value = self._cache[key] = make()
        return value

    # ---------------------------------------------------------------- state
    @property
    def segment_positions(self) -> np.ndarray:
        """Return the segments' centres in the world, (n, 3) m, head first."""
        return self._cached('pos', lambda: np.array(self._pos))

    @property
    def segment_quaternions(self) -> np.ndarray:
        """Return the segments' orientations in the world, (n, 4) xyzw, head first."""
        return self._cached('quat', lambda: np.array(self._quat))

    @property
    def segment_velocities(self) -> np.ndarray:
        """Return the velocities of the segments' centres in the world, (n, 3) m/s."""
        return self._cached('vel', lambda: np.array(self._vel))

    @property
    def segment_headings(self) -> np.ndarray:
        """Return the segments' yaws (x axis projected on the ground), (n,) rad."""
        return self._cached('yaw', lambda: quaternion.yaws(self._quat))

    @property
    def head_angular_velocity(self) -> np.ndarray:
        """Return the head's angular velocity in the world, rad/s."""
        return self._cached('hw', lambda: np.array(self._hw))

    @property
    def joint_positions(self) -> np.ndarray:
        """Return the measured joint angles, rad, in joint_names order."""
        return self._cached('jp', lambda: np.array([s[0] for s in self._js]))

    @property
    def joint_velocities(self) -> np.ndarray:
        """Return the measured joint speeds, rad/s, in joint_names order."""
        return self._cached('jv', lambda: np.array([s[1] for s in self._js]))

    @property
    def joint_efforts(self) -> np.ndarray:
        """Return the servo torques applied in the last step, N m, in joint_names order."""
        return self._cached('je', lambda: np.array([s[3] for s in self._js]))

    @property
    def head_position(self) -> np.ndarray:
        """Return the head's centre in the world, m (x, y, z)."""
        return self.segment_positions[0]

    @property
    def head_quaternion(self) -> np.ndarray:
        """Return the head's orientation in the world (x, y, z, w)."""
        return self.segment_quaternions[0]

    @property
    def head_linear_velocity(self) -> np.ndarray:
        """Return the head centre's velocity in the world, m/s."""
        return self.segment_velocities[0]

    @property
    def head_yaw(self) -> float:
        """Return the head's yaw in the world, rad, in (-pi, pi]."""
        return quaternion.yaw(*self._quat[0])

    @property
    def head_yaw_rate(self) -> float:
        """Return the head's angular velocity about the world's z axis, rad/s."""
        return self._hw[2]

    @property
    def com_position(self) -> np.ndarray:
        """Return the centre of mass of the segments, m (the body's odometry point)."""
        w = self._seg_mass / self._seg_mass.sum()
        return w @ self.segment_positions

    @property
    def com_velocity(self) -> np.ndarray:
        """Return the velocity of the segments' centre of mass, m/s."""
        w = self._seg_mass / self._seg_mass.sum()
        return w @ self.segment_velocities

    @property
    def body_yaw(self) -> float:
        """Return the virtual chassis yaw, rad: the direction of the mean segment heading."""
        h = self.segment_headings
        return float(math.atan2(np.sin(h).sum(), np.cos(h).sum()))

    def imu(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Return the head IMU: (quaternion xyzw, angular velocity, linear acceleration).

        Angular velocity (rad/s) and linear acceleration (m/s^2, specific force: gravity
        included, as an accelerometer measures it) are in the head's own frame.
        """
        r = quaternion.matrix(self._quat[0])
        acc = np.array(self._head_acc) + np.array([0.0, 0.0, GRAVITY_M_S2])
        return np.array(self._quat[0]), r.T @ self.head_angular_velocity, r.T @ acc

    # ---------------------------------------------------------------- camera
    def camera_intrinsics(self) -> tuple[float, float, float, float]:
        """Return (fx, fy, cx, cy) of the head camera, px."""
        p = self.params
        return camera_intrinsics(p.camera_width_px, p.camera_height_px, p.camera_hfov_rad)

    def render_camera(self) -> np.ndarray:
        """Render the head camera (TinyRenderer); returns an (H, W, 3) uint8 RGB image."""
        p = self.params
        w, h = p.camera_width_px, p.camera_height_px
        r = quaternion.matrix(self.head_quaternion)
        cx, cz = camera_offset(p.segment_length_m, p.segment_height_m)
        eye = self.head_position + r @ np.array([cx, 0.0, cz])
        target = eye + r[:, 0]
        fx = camera_intrinsics(w, h, p.camera_hfov_rad)[0]
        vfov_deg = math.degrees(2.0 * math.atan((h / 2.0) / fx))
        c = self.client
        view = c.computeViewMatrix(eye.tolist(), target.tolist(), r[:, 2].tolist())
        proj = c.computeProjectionMatrixFOV(vfov_deg, w / h, p.camera_near_m, p.camera_far_m)
        img = c.getCameraImage(w, h, view, proj, renderer=pybullet.ER_TINY_RENDERER,
                               flags=pybullet.ER_NO_SEGMENTATION_MASK)
        rgba = np.asarray(img[2], dtype=np.uint8).reshape(h, w, 4)
        return np.ascontiguousarray(rgba[:, :, :3])
