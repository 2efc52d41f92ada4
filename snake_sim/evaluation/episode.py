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
One run of gait and simulation in one process: run_episode() -> EpisodeResult.

    from snake_gait.params import GaitParams
    from snake_sim.evaluation.episode import run_episode
    res = run_episode(GaitParams.from_winding(math.pi / 3, omega=1.25 * math.pi),
                      duration_s=8.0)
    res.metrics['head_yaw_rate_deg_s']['peak'], res.metrics['speed_m_s']

No camera unless asked (it is most of the cost); a tuner can call this dozens of times.

pipeline=True runs what the ROS pipeline does (gait_node + sim_node in sim-owned time):
the gait ticks at command_rate_hz (default 50 Hz, gait_node's rate), the servos follow each
command as sim_node does between commands (snake_sim.physics.actuation: the ideal path or a
board's, through the driver's chain and link), and the gait
reads the modelled head IMU (snake_sim.physics.sensors.ImuModel: rate, latency, noise, bias,
orientation from sim_params), every sample delivered since its previous tick with its age.
"""

import dataclasses
import math
import time
import typing

import numpy as np

from snake_common import quaternion
from snake_common.validation import in_range
from snake_gait.corrections import HeadSensors
from snake_gait.generator import GaitGenerator
from snake_gait.loop import GaitLoop
from snake_gait.node_settings import GaitNodeSettings
from snake_sim.evaluation.metrics import compute_metrics
from snake_sim.physics.actuation import make_actuation
from snake_sim.physics.params import SimParams
from snake_sim.physics.sensors import ImuModel
from snake_sim.physics.sim import SnakeSim

PIPELINE_COMMAND_RATE_HZ = 50.0     # gait_node's default rate_hz
PIPELINE_EXTRAPOLATION_S = 0.05     # sim_node's default command_extrapolation_s

# Series recorded every physics step (name -> shape of one sample; n = segments). The
# rest (head_xyz, head_vel, head_yaw, head_yaw_rate, tail_xy, com_xy, com_vel, body_yaw,
# imu_angvel, imu_acc) is derived from them after the run, vectorised.
_SCALARS = ('t', 'phase', 'omega', 'alpha', 'gamma', 'correction')
_JOINT_SERIES = ('joint_targets', 'joint_target_vel', 'joint_positions', 'joint_velocities')


def settle_time(gait_params):
    """Return the time (s) the generator needs to ramp alpha and omega in, plus one cycle."""
    p = gait_params
    ramp = max(p.alpha / p.alpha_rate_rad_s, abs(p.omega) / p.omega_accel_rad_s2)
    return ramp + 2.0 * math.pi / max(abs(p.omega), 1e-6)


@dataclasses.dataclass
class EpisodeResult:
    """
    What one episode gives: parameters, time series, camera frames and metrics.

    series: dict of numpy arrays, one row per physics step (see _SERIES; joint arrays in
    joint_names order). frames: list of (H, W, 3) uint8 RGB images (None without camera),
    frame_times: their sim times, s. metrics: see snake_sim.evaluation.metrics.compute_metrics.
    topics: what the nodes would have published (snake_sim.evaluation.topics.TopicLog), with
    run_episode(record_topics=True); None otherwise.
    """

    gait_params: object
    sim_params: SimParams
    duration_s: float
    joint_names: tuple
    series: dict
    metrics: dict
    frames: list | None = None
    frame_times: np.ndarray | None = None
    wall_time_s: float = 0.0
    steps: int = 0
    topics: object = None

    @property
    def real_time_factor(self):
        """Return simulated seconds per wall-clock second."""
        return self.duration_s / self.wall_time_s if self.wall_time_s > 0 else math.inf


def run_episode(gait_params, sim_params=None, duration_s=10.0, *, camera=False,
                command_rate_hz=None, settle_cycles=1.0, client=None, gui=False,
                real_time=False, progress=None, on_step=None, generator=None,
                metrics_fn=None, pipeline=False,
                command_extrapolation_s=PIPELINE_EXTRAPOLATION_S, on_start=None,
                actuation='ideal', actuation_phase_s=0.0, actuation_baud=0,
                actuation_servo_class='none', record_topics=False,
                actuation_pulse_phase_s=0.0):
    """
    Run the gait on the simulated snake for duration_s seconds of sim time.

    gait_params: snake_gait.params.GaitParams (the generator starts at rest and ramps in);
    sim_params: SimParams (n_segments must match); camera: record the head camera at
    camera_rate_hz; command_rate_hz: how often the gait sends joint targets (default: every
    physics step); client: a BulletClient to build the world in (default: a private DIRECT
    one); gui: open a window (with real_time, paced to the wall clock); progress:
    callable(fraction, sim_time_s, wall_time_s) called about twice a second;
    on_step: callable(sim, gait_output, generator) called after each gait tick (live
    changes); returning True ends the episode after that step (a task that is done; the
    result's duration_s is then the time simulated). on_start: callable(sim) called once
    the world is built, before the first step (e.g. to add a task's objects). generator:
    anything with step(dt, sensors=None) returning a snake_gait.generator.GaitOutput (all
    joints, in joint_names order), used instead of GaitGenerator(gait_params), e.g. to feed
    recorded inputs at their sim times (replay).
    metrics_fn: callable(series, frames, frame_times) returning the metrics dict, instead of
    compute_metrics against gait_params' omega and alpha (real_time_factor and wall_time_s
    are added to it). pipeline: run the ROS pipeline's loop (module docstring):
    command_rate_hz then defaults to 50 Hz and the gait ticks at exact multiples of its
    period (first at one period, as gait_node's timer); command_extrapolation_s: how long the
    servos follow a command's velocity (sim_node's parameter); actuation, actuation_phase_s,
    actuation_baud, actuation_servo_class: the command path (sim_node's parameters: 'ideal',
    or a board through the driver's chain and link, its frames at actuation_phase_s, the
    servo class its chain compensates); actuation_pulse_phase_s: when a PWM board's output
    pulses start (s; the gait ticks at multiples of its period). record_topics: keep what
    gait_node and sim_node would publish, at their rates (result.topics, for a rosbag2).
    Raises ValueError for bad arguments.
    """
    sp = sim_params if sim_params is not None else SimParams(n_segments=gait_params.n_segments)
    if sp.n_segments != gait_params.n_segments:
        raise ValueError(f'n_segments: the gait has {gait_params.n_segments} but the '
                         f'simulation {sp.n_segments}')
    duration_s = in_range('duration_s', duration_s, 0.0, 1e5, low_open=True, unit='s')
    rate = sp.physics_rate_hz
    if pipeline and command_rate_hz is None:
        command_rate_hz = PIPELINE_COMMAND_RATE_HZ
    command_extrapolation_s = in_range('command_extrapolation_s', command_extrapolation_s,
                                       0.0, 1.0, unit='s')
    cmd_rate = rate if command_rate_hz is None else in_range(
        'command_rate_hz', command_rate_hz, 1.0, rate, unit='Hz (up to physics_rate_hz)')
    every = max(1, int(round(rate / cmd_rate)))
    n_steps = int(round(duration_s * rate))

    sim = SnakeSim(sp, client=client, gui=gui)
    try:
        if on_start is not None:
            on_start(sim)
        gen = GaitGenerator(gait_params) if generator is None else generator
        recorder = SeriesRecorder(len(sim.joint_names), sp.n_segments, n_steps)
        frames: typing.Any = [] if camera else None
        frame_times: typing.Any = [] if camera else None
        frame_dt = 1.0 / sp.camera_rate_hz
        next_frame = 0.0
        phase_prev = 0.0
        phase_acc = 0.0
        out = None
        wall0 = time.perf_counter()
        next_report = wall0 + 0.5
        if pipeline:
            follower = make_actuation(actuation, sim.joint_names, command_extrapolation_s,
                                      phase_s=actuation_phase_s, baud=actuation_baud,
                                      step_s=sp.dt_s, servo_class=actuation_servo_class,
                                      pulse_phase_s=actuation_pulse_phase_s)
            tick = _PipelineTick(sim, gen, gait_params, cmd_rate, follower)
            timing = getattr(follower, 'timing', None)
            if timing is not None:
                # What driver_node (or sim_node's board) publishes on actuation/timing and
                # gait_node takes (snake_gait.loop.GaitLoop.set_actuation_timing).
                tick.loop.set_actuation_timing(*timing)
        topics = None
        if record_topics:
            from snake_sim.evaluation.topics import TopicLog
            topics = TopicLog(sp, gait_rate_hz=cmd_rate if pipeline else PIPELINE_COMMAND_RATE_HZ,
                              imu_model=tick.imu if pipeline else None)
        done = False
        for i in range(n_steps):
            if pipeline:
                out = tick.before_step(out)
                if tick.ticked:
                    if topics is not None:
                        topics.gait_tick(tick.last_tick_s, out)
                    phase_acc += (out.phase - phase_prev + math.pi) % (2.0 * math.pi) - math.pi
                    phase_prev = out.phase
                    if on_step is not None:
                        done = on_step(sim, out, gen) is True
            elif i % every == 0:
                sensors = HeadSensors(sim.head_yaw, sim.head_yaw_rate)
                out = gen.step(every / rate, sensors=sensors)
                sim.set_joint_targets(out.positions, out.velocities)
                if topics is not None:
                    topics.gait_sample(sim.time_s, out)
                phase_acc += (out.phase - phase_prev + math.pi) % (2.0 * math.pi) - math.pi
                phase_prev = out.phase
                if on_step is not None:
                    done = on_step(sim, out, gen) is True
            sim.step()
            delivered = tick.after_step() if pipeline else None
            if topics is not None:
                topics.after_step(sim, delivered)
            recorder.record(sim, out, phase_acc)
            if camera and sim.time_s + 1e-9 >= next_frame:
                frames.append(sim.render_camera())
                frame_times.append(sim.time_s)
                next_frame += frame_dt
            if real_time:
                lag = sim.time_s - (time.perf_counter() - wall0)
                if lag > 0.0:
                    time.sleep(lag)
            if progress is not None and time.perf_counter() >= next_report:
                next_report += 0.5
                progress((i + 1) / n_steps, sim.time_s, time.perf_counter() - wall0)
            if done:
                n_steps = i + 1
                duration_s = sim.time_s
                break
        wall = time.perf_counter() - wall0
        joint_names = sim.joint_names
    finally:
        sim.close()

    series = recorder.series(sp)
    frame_times = None if frame_times is None else np.asarray(frame_times)
    if metrics_fn is None:
        metrics = compute_metrics(series, gait_params.omega, gait_params.alpha,
                                  sp.body_length_m, rate, frames, frame_times, settle_cycles)
    else:
        metrics = metrics_fn(series, frames, frame_times)
    metrics['real_time_factor'] = duration_s / wall if wall > 0 else None
    metrics['wall_time_s'] = wall
    return EpisodeResult(gait_params, sp, duration_s, joint_names, series, metrics, frames,
                         frame_times, wall, n_steps, topics)


class _PipelineTick:
    """
    The gait_node + sim_node loop in sim-owned time, one physics step at a time.

    The gait side is gait_node's own loop (snake_gait.loop.GaitLoop): its dt rule on
    integer-nanosecond tick times, its IMU sample rule (the stamp sim_node would put on each
    sample, its age at the tick) and its watchdog. The servo side is follower, the command
    path (snake_sim.physics.actuation: the ideal one, or the robot's chain, link and board).
    """

    def __init__(self, sim, gen, params, rate_hz, follower):
        self.sim = sim
        self.loop = GaitLoop(params, GaitNodeSettings(rate_hz=rate_hz), generator=gen)
        self._period_ns = int(round(1e9 / rate_hz))
        self.last_tick_s = None        # the latest tick's time, s
        self.imu = ImuModel(sim.params)
        self.follower = follower       # the command path (snake_sim.physics.actuation)
        self.k = 1                     # the next gait tick is at k periods
        self.ticked = False
        self._dt = sim.params.dt_s

    def before_step(self, out):
        """Tick the gait if its time has come before the next physics step; apply targets."""
        sim = self.sim
        # Tick times as gait_node sees them on /clock (integer ns).
        t_ns = self.k * self._period_ns
        t_tick = t_ns * 1e-9
        # sim_node steps every physics step up to the period's end, publishes the clock,
        # and gait_node's timer ticks at that clock: the gait runs once the next physics
        # step would pass its tick time.
        self.ticked = sim.time_s + self._dt > t_tick + 1e-9
        if self.ticked:
            self.last_tick_s = t_tick
            out = self.loop.tick(t_ns).output
            # The command is for the tick's time (which lies between physics steps), or
            # command_lead_s after it when the path reported its lead; it arrives at the tick.
            self.follower.command(t_tick + self.loop.command_lead_s, out.positions,
                                  out.velocities, now_s=t_tick)
            self.k += 1
        if self.follower.active:
            pos, vel = self.follower.targets(sim.time_s)
            sim.set_joint_targets(pos, vel)
        if out is None:   # before the first tick: the straight snake, as gait_node's absence
            out = _idle_output(sim)
        return out

    def after_step(self):
        """Let the IMU model take and deliver its samples for the step just made; return them."""
        got = self.imu.update(self.sim.time_s, self.sim.imu)
        for s in got:
            # Stamped as sim_node stamps it (sim time, integer ns); it reaches gait_node at
            # its delivery time, never before its stamp.
            stamp_ns = int(round(s.t_s * 1e9))
            sec, nanosec = divmod(stamp_ns, 10**9)
            arrival_ns = int(round(s.delivery_s * 1e9))
            now_s = (sec + nanosec * 1e-9 if arrival_ns <= stamp_ns
                     else arrival_ns * 1e-9)
            self.loop.imu(sec, nanosec, s.orientation, s.angular_velocity[2], now_s)
        return got


def _idle_output(sim):
    from snake_gait.generator import GaitOutput
    n = len(sim.joint_names)
    return GaitOutput(names=sim.joint_names, positions=np.zeros(n), velocities=np.zeros(n),
                      phase=0.0, omega=0.0, alpha=0.0, gamma=0.0, correction=0.0,
                      correction_g=0.0, correction_h=0.0, caterpillar_weight=0.0,
                      flags=frozenset())


class SeriesRecorder:
    """
    The physics-rate series of a run, one row per physics step (episode and sim_node).

    record(sim, out, phase) after each step: the simulator's ground truth, and the gait's
    values from out (a GaitOutput; None: the gait columns are NaN, to be filled with
    set_gait) with phase unwrapped (rad). series(sim_params) returns the arrays, trimmed,
    with the derived series added. Grows as needed beyond capacity rows.
    """

    def __init__(self, n_joints, n_segments, capacity=4096):
        """Preallocate capacity rows for n_joints joints and n_segments segments."""
        self.n = 0
        cap = max(1, int(capacity))
        self._data = {k: np.zeros(cap) for k in _SCALARS}
        self._data.update({k: np.zeros((cap, n_joints)) for k in _JOINT_SERIES})
        self._data['seg_xyz'] = np.zeros((cap, n_segments, 3))
        self._data['seg_vel'] = np.zeros((cap, n_segments, 3))
        self._data['seg_quat'] = np.zeros((cap, n_segments, 4))
        self._data['head_angvel'] = np.zeros((cap, 3))

    def record(self, sim, out=None, phase=math.nan):
        """Append the state after the step just made (sim: a SnakeSim)."""
        i = self.n
        series = self._data
        if i >= series['t'].shape[0]:
            for k, v in series.items():
                series[k] = np.concatenate([v, np.zeros_like(v)])
        self.n = i + 1
        series['t'][i] = sim.time_s
        series['seg_xyz'][i] = sim._pos
        series['seg_vel'][i] = sim._vel
        series['seg_quat'][i] = sim._quat
        series['head_angvel'][i] = sim._hw
        series['joint_targets'][i] = sim._targets
        js = sim._js
        series['joint_positions'][i] = [j[0] for j in js]
        series['joint_velocities'][i] = [j[1] for j in js]
        if out is None:
            for k in ('phase', 'omega', 'alpha', 'gamma', 'correction'):
                series[k][i] = math.nan
            series['joint_target_vel'][i] = sim._target_vel
            return
        series['phase'][i] = phase
        series['omega'][i] = out.omega
        series['alpha'][i] = out.alpha
        series['gamma'][i] = out.gamma
        series['correction'][i] = out.correction
        series['joint_target_vel'][i] = out.velocities

    def set_gait(self, times_s, phase, omega, alpha, gamma, correction):
        """
        Fill the gait columns from gait reports: each row takes the last one before it.

        times_s: when each report took effect (s, sim time, increasing); phase: the gait's
        phase (rad, wrapped or not: unwrapped here). Rows before the first stay NaN.
        """
        t = self._data['t'][:self.n]
        k = np.searchsorted(np.asarray(times_s, dtype=float), t - 1e-9, side='left') - 1
        have = k >= 0
        values = {'phase': np.unwrap(np.asarray(phase, dtype=float)), 'omega': omega,
                  'alpha': alpha, 'gamma': gamma, 'correction': correction}
        for name, v in values.items():
            col = np.full(self.n, math.nan)
            col[have] = np.asarray(v, dtype=float)[k[have]]
            self._data[name][:self.n] = col

    def series(self, sim_params):
        """Return the arrays recorded (trimmed to the rows recorded) and the derived ones."""
        out = {k: v[:self.n] for k, v in self._data.items()}
        _derive(out, sim_params)
        return out


def _derive(series, sp):
    """Add the derived series: head, tail, centre of mass, virtual chassis, IMU."""
    from scipy.spatial.transform import Rotation
    from snake_sim.physics.params import GRAVITY_M_S2
    xyz, vel, quat = series['seg_xyz'], series['seg_vel'], series['seg_quat']
    series['head_xyz'] = xyz[:, 0]
    series['head_vel'] = vel[:, 0]
    series['head_quat'] = quat[:, 0]
    series['tail_xy'] = xyz[:, -1, :2]
    # Equal segment masses: the centre of mass of the segments is their mean.
    series['com_xy'] = xyz[:, :, :2].mean(axis=1)
    series['com_vel'] = vel[:, :, :2].mean(axis=1)
    yaw = quaternion.yaws(quat)
    series['head_yaw'] = yaw[:, 0]
    series['body_yaw'] = np.arctan2(np.sin(yaw).sum(axis=1), np.cos(yaw).sum(axis=1))
    series['head_yaw_rate'] = series['head_angvel'][:, 2]
    # IMU in the head's frame: R^T w, and R^T (dv/dt + g) with the step's backward difference.
    # Thousands of quaternions at once: scipy's Rotation is 4x faster than the numpy expression.
    r = Rotation.from_quat(series['head_quat']).as_matrix()    # (steps, 3, 3)
    series['imu_angvel'] = np.einsum('tji,tj->ti', r, series['head_angvel'])
    acc = np.diff(series['head_vel'], axis=0, prepend=np.zeros((1, 3))) * sp.physics_rate_hz
    acc[:, 2] += GRAVITY_M_S2
    series['imu_acc'] = np.einsum('tji,tj->ti', r, acc)
