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

pipeline=True runs the ROS pipeline's own loops (gait_node + sim_node in sim-owned time,
lockstep): the gait side is gait_node's loop (snake_gait.loop.GaitLoop), ticking at
command_rate_hz (default 50 Hz, gait_node's rate) on each /clock; the simulation side is
sim_node's loop (snake_sim.physics.loop.SimLoop, in lockstep), which takes each tick's
output as joint_commands (stamped as gait_node stamps them), follows it through the command
path (snake_sim.physics.actuation: the ideal path or a board's, through the driver's chain
and link), steps the period's physics and publishes the modelled head IMU
(snake_sim.physics.sensors.ImuModel: rate, latency, noise, bias, orientation from
sim_params), every sample reaching the gait at its delivery time. So an in-process figure
is a figure of the nodes' own code. The series are the simulator's ground truth at every
physics step (snake_sim.physics.recorder.SeriesRecorder, as sim_node's report records).
"""

import dataclasses
import math
import time
import typing

import numpy as np

from snake_common.validation import in_range
from snake_gait.corrections import HeadSensors
from snake_gait.generator import GaitGenerator
from snake_gait.loop import GaitLoop
from snake_gait.node_settings import GaitNodeSettings
from snake_sim.evaluation.metrics import compute_metrics
from snake_sim.physics.loop import CAMERA, CLOCK, Clocks, IMU, SimLoop
from snake_sim.physics.params import SimNodeSettings, SimParams
from snake_sim.physics.recorder import SeriesRecorder
from snake_sim.physics.sim import SnakeSim

PIPELINE_COMMAND_RATE_HZ = 50.0     # gait_node's default rate_hz
PIPELINE_EXTRAPOLATION_S = 0.05     # sim_node's default command_extrapolation_s


def settle_time(gait_params):
    """Return the time (s) the generator needs to ramp alpha and omega in, plus one cycle."""
    p = gait_params
    ramp = max(p.alpha / p.alpha_rate_rad_s, abs(p.omega) / p.omega_accel_rad_s2)
    return ramp + 2.0 * math.pi / max(abs(p.omega), 1e-6)


@dataclasses.dataclass
class EpisodeResult:
    """
    What one episode gives: parameters, time series, camera frames and metrics.

    series: dict of numpy arrays, one row per physics step (snake_sim.physics.recorder;
    joint arrays in joint_names order). frames: list of (H, W, 3) uint8 RGB images (None
    without camera), frame_times: their sim times, s. metrics: see
    snake_sim.evaluation.metrics.compute_metrics.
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
                actuation_pulse_phase_s=0.0, gait_loop=None, command_feed=None):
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
    gait_loop: the gait side to tick instead of the GaitLoop built here (make_gait_loop),
    with GaitLoop's interface (in the pipeline, a GaitLoop whose GaitNodeSettings.rate_hz is
    the command rate): what commands it while the run goes, e.g. snake-replay's joy and
    gait/command drivers, which hand it the bag's messages due before each tick, or the
    keyboard of snake-sim --gui, which sends it gait/command as teleop_node does.
    command_feed: no gait; sim_node's loop alone (SimLoop in sim-owned time, as fast as
    possible, no lockstep), with command_feed.deliver(sim_loop, t_s)
    called before the first physics step and after each one (t_s: the sim time reached) to
    hand it the joint_commands due (snake-replay's joint_commands replay); the series'
    gait values are then NaN. Raises ValueError for bad arguments.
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

    run = _Run(sp, n_steps, camera, real_time, progress, on_step)
    if command_feed is not None:
        settings = SimNodeSettings(
            gui=gui, real_time=False, publish_clock=True, lockstep=False,
            camera_enabled=camera, command_extrapolation_s=command_extrapolation_s,
            actuation=actuation, actuation_phase_s=actuation_phase_s,
            actuation_baud=actuation_baud, actuation_servo_class=actuation_servo_class)
        _run_sim_loop(run, command_feed, settings, client, on_start, actuation_pulse_phase_s,
                      record_topics)
    elif pipeline:
        settings = SimNodeSettings(
            gui=gui, real_time=False, publish_clock=True, lockstep=True,
            lockstep_period_s=1.0 / cmd_rate, camera_enabled=camera, command_timeout_s=0.0,
            command_extrapolation_s=command_extrapolation_s, actuation=actuation,
            actuation_phase_s=actuation_phase_s, actuation_baud=actuation_baud,
            actuation_servo_class=actuation_servo_class)
        _run_pipeline(run, gait_params, generator, cmd_rate, settings, client, on_start,
                      actuation_pulse_phase_s, record_topics, gait_loop)
    else:
        _run_direct(run, gait_params, generator, every, client, gui, on_start, record_topics,
                    gait_loop)
    if run.done:
        n_steps, duration_s = run.steps, run.time_s
    wall = run.wall_s
    series = run.recorder.series(sp)
    frames = run.frames
    frame_times = None if run.frame_times is None else np.asarray(run.frame_times)
    if metrics_fn is None:
        metrics = compute_metrics(series, gait_params.omega, gait_params.alpha,
                                  sp.body_length_m, rate, frames, frame_times, settle_cycles)
    else:
        metrics = metrics_fn(series, frames, frame_times)
    metrics['real_time_factor'] = duration_s / wall if wall > 0 else None
    metrics['wall_time_s'] = wall
    return EpisodeResult(gait_params, sp, duration_s, run.joint_names, series, metrics,
                         frames, frame_times, wall, n_steps, run.topics)


class _Run:
    """What both loops share: the recorder, the camera, pacing, progress, the end."""

    def __init__(self, sp, n_steps, camera, real_time, progress, on_step):
        self.sp = sp
        self.n_steps = n_steps
        self.real_time = real_time
        self.progress = progress
        self.on_step = on_step
        self.recorder: typing.Any = None    # a SeriesRecorder once the world is built
        self.topics: typing.Any = None
        self.frames: typing.Any = [] if camera else None
        self.frame_times: typing.Any = [] if camera else None
        self.out = None              # the gait's latest output
        self.phase_prev = 0.0
        self.phase_acc = 0.0         # its phase, unwrapped
        self.steps = 0               # physics steps made
        self.done = False            # on_step ended the episode
        self.time_s = 0.0
        self.wall0 = time.perf_counter()
        self.next_report = self.wall0 + 0.5
        self.wall_s = 0.0
        self.joint_names = ()

    def start(self, sim):
        """Take the built world: size the recorder, start the clock."""
        self.joint_names = sim.joint_names
        self.recorder = SeriesRecorder(len(sim.joint_names), self.sp.n_segments, self.n_steps)
        self.wall0 = time.perf_counter()
        self.next_report = self.wall0 + 0.5

    def gait(self, sim, out, gen):
        """Take a gait output (sent): its phase; call on_step, which may end the run."""
        self.out = out
        self.phase_acc += (out.phase - self.phase_prev + math.pi) % (2.0 * math.pi) - math.pi
        self.phase_prev = out.phase
        if self.on_step is not None:
            self.done = self.on_step(sim, out, gen) is True

    def stepped(self, sim, frame=None):
        """
        Record the physics step just made; return True when the run ends with it.

        frame: the head camera's image due at this step (the pipeline's), else rendered here
        when due (camera on).
        """
        self.recorder.record(sim, self.out, self.phase_acc)
        if frame is not None:
            self.frames.append(frame)
            self.frame_times.append(sim.time_s)
        self.steps += 1
        self.time_s = sim.time_s
        if self.real_time:
            lag = sim.time_s - (time.perf_counter() - self.wall0)
            if lag > 0.0:
                time.sleep(lag)
        if self.progress is not None and time.perf_counter() >= self.next_report:
            self.next_report += 0.5
            self.progress(self.steps / self.n_steps, sim.time_s,
                          time.perf_counter() - self.wall0)
        return self.done or self.steps >= self.n_steps

    def finish(self):
        """Note the wall time the loop took (it is over)."""
        self.wall_s = time.perf_counter() - self.wall0


def make_gait_loop(gait_params, sim_params=None, command_rate_hz=None, pipeline=False,
                   generator=None):
    """
    Return the GaitLoop run_episode ticks for these arguments (gait_node's loop).

    Its rate is the command rate: run_episode's command_rate_hz, default 50 Hz in the
    pipeline (gait_node's) and the physics rate on the direct path (at most 1000 Hz there,
    gait_node's limit; the direct path steps it by the physics steps between ticks).
    generator: what it advances (default GaitGenerator(gait_params)).
    """
    if command_rate_hz is None:
        if pipeline:
            command_rate_hz = PIPELINE_COMMAND_RATE_HZ
        else:
            sp = sim_params if sim_params is not None else SimParams(
                n_segments=gait_params.n_segments)
            command_rate_hz = sp.physics_rate_hz
    if not pipeline:
        command_rate_hz = min(command_rate_hz, 1000.0)
    gen = GaitGenerator(gait_params) if generator is None else generator
    return GaitLoop(gait_params, GaitNodeSettings(rate_hz=command_rate_hz), generator=gen)


def _run_direct(run, gait_params, generator, every, client, gui, on_start, record_topics,
                gait_loop=None):
    """
    Step gait_node's loop every `every` physics steps on the exact head yaw (no IMU).

    The loop (snake_gait.loop.GaitLoop.step) is given the simulator's head yaw and yaw rate
    instead of IMU samples, and advanced by the physics steps between its ticks; its output
    goes straight to the simulated servos. Sim only: the exact yaw, no sensor and no
    command path.
    """
    sp = run.sp
    rate = sp.physics_rate_hz
    sim = SnakeSim(sp, client=client, gui=gui)
    try:
        if on_start is not None:
            on_start(sim)
        loop = gait_loop if gait_loop is not None else make_gait_loop(
            gait_params, sp, rate / every, generator=generator)
        gen = loop.gen
        run.start(sim)
        if record_topics:
            from snake_sim.evaluation.topics import TopicLog
            run.topics = TopicLog(sp, gait_rate_hz=PIPELINE_COMMAND_RATE_HZ)
        frame_dt = 1.0 / sp.camera_rate_hz
        next_frame = 0.0
        for i in range(run.n_steps):
            if i % every == 0:
                sensors = HeadSensors(sim.head_yaw, sim.head_yaw_rate)
                out = loop.step(every / rate, sim.time_s, sensors=sensors).output
                sim.set_joint_targets(out.positions, out.velocities)
                if run.topics is not None:
                    run.topics.gait_sample(sim.time_s, out)
                run.gait(sim, out, gen)
            sim.step()
            if run.topics is not None:
                run.topics.after_step(sim, None)
            frame = None
            if run.frames is not None and sim.time_s + 1e-9 >= next_frame:
                frame = sim.render_camera()
                next_frame += frame_dt
            if run.stepped(sim, frame):
                break
        run.finish()
    finally:
        sim.close()


def _sim_loop(sp, settings, client, pulse_phase_s):
    """
    Return (sim_node's loop, box) for an in-process run in sim-owned time.

    Its node clock is box['clock_ns'], which the caller sets to the /clock it published
    last (sim time, integer ns).
    """
    box = {'clock_ns': 0}
    sim_loop = SimLoop(sp, settings, Clocks(time.monotonic_ns, lambda: box['clock_ns']),
                       client=client, actuation_pulse_phase_s=pulse_phase_s)
    return sim_loop, box


def _run_pipeline(run, gait_params, generator, rate_hz, settings, client, on_start,
                  pulse_phase_s, record_topics, gait_loop=None):
    """
    Run gait_node's loop and sim_node's loop in sim-owned time, as the lockstep pipeline.

    The gait side is gait_node's own loop (snake_gait.loop.GaitLoop): its dt rule on
    integer-nanosecond tick times, its IMU sample rule and its watchdog; it ticks at each
    /clock the simulation publishes and its output goes in as joint_commands, stamped as
    gait_node stamps them. The simulation side is sim_node's own loop
    (snake_sim.physics.loop.SimLoop, in lockstep): the command path, the time mapping, the
    physics steps of each period and the IMU samples it publishes, each of which reaches
    the gait at its delivery time.
    """
    sp = run.sp
    loop = gait_loop if gait_loop is not None else make_gait_loop(
        gait_params, sp, rate_hz, pipeline=True, generator=generator)
    gen = loop.gen
    sim_loop, box = _sim_loop(sp, settings, client, pulse_phase_s)
    sim = sim_loop.sim
    try:
        if on_start is not None:
            on_start(sim)
        run.start(sim)
        run.out = _idle_output(sim)   # before the first tick: the straight snake
        timing = sim_loop.actuation_timing
        if timing is not None:
            # What sim_node's board publishes on actuation/timing and gait_node takes.
            loop.set_actuation_timing(*timing)
        if record_topics:
            from snake_sim.evaluation.topics import TopicLog
            run.topics = TopicLog(sp, gait_rate_hz=rate_hz, imu_model=sim_loop.imu)

        def on_physics_step(outputs):
            delivered = []
            frame = None
            for pub in outputs.publications:
                if pub.kind == IMU:
                    s = pub.data
                    delivered.append(s)
                    # Stamped by sim_node (sim time, integer ns); it reaches gait_node at its
                    # delivery time, never before its stamp.
                    sec, nanosec = divmod(pub.stamp_ns, 10**9)
                    arrival_ns = int(round(s.delivery_s * 1e9))
                    now_s = (sec + nanosec * 1e-9 if arrival_ns <= pub.stamp_ns
                             else arrival_ns * 1e-9)
                    loop.imu(sec, nanosec, s.orientation, s.angular_velocity[2], now_s)
                elif pub.kind == CAMERA:
                    frame = pub.data
            if run.topics is not None:
                run.topics.after_step(sim, delivered)
            if run.stepped(sim, frame):
                sim_loop.stop()

        sim_loop.on_step = on_physics_step
        sim_loop.tick()          # the first period: no command (gait_node's timer waits one)
        while not sim_loop.finished:
            clock = [p for p in sim_loop.clock_timer().publications if p.kind == CLOCK]
            if not clock:   # the last command opened no period (rejected: not finite)
                raise RuntimeError(f"lockstep stalled at {sim.time_s:.3f} s: the gait's "
                                   'joint_commands did not advance the simulation')
            t_ns = clock[-1].stamp_ns       # gait_node's timer ticks at this /clock
            box['clock_ns'] = t_ns
            out = loop.tick(t_ns).output
            if run.topics is not None:
                run.topics.gait_tick(t_ns * 1e-9, out)
            run.gait(sim, out, gen)
            # joint_commands as gait_node stamps it: the tick, or the command path's lead
            # ahead of it; the next period's steps come back through on_physics_step.
            stamp_ns = t_ns + int(round(loop.command_lead_s * 1e9))
            sim_loop.command(out.names, out.positions.tolist(), out.velocities.tolist(),
                             *divmod(stamp_ns, 10**9))
        run.finish()
    finally:
        sim_loop.close()


def _run_sim_loop(run, feed, settings, client, on_start, pulse_phase_s, record_topics):
    """
    Run sim_node's loop alone in sim-owned time, fed joint_commands by feed (no gait).

    SimLoop as sim_node runs with publish_clock and without lockstep, as fast as possible:
    its node clock is the /clock it publishes (sim time), so its command timeout and its
    command times are in sim time. After every physics step (and before the first) feed
    hands it what arrives by then (feed.deliver(sim_loop, t_s)), through SimLoop.command:
    sim_node's command rules (rejection, the command time from the stamp, the command
    path, the timeout).
    """
    sp = run.sp
    sim_loop, box = _sim_loop(sp, settings, client, pulse_phase_s)
    sim = sim_loop.sim
    try:
        if on_start is not None:
            on_start(sim)
        run.start(sim)
        run.out = None        # no gait: the recorder takes the targets from the simulation
        if record_topics:
            from snake_sim.evaluation.topics import TopicLog
            run.topics = TopicLog(sp, gait_rate_hz=PIPELINE_COMMAND_RATE_HZ,
                                  imu_model=sim_loop.imu)

        def arrive():
            # What reaches sim_node by the sim time reached, then the targets in force.
            box['clock_ns'] = int(round(sim.time_s * 1e9))
            feed.deliver(sim_loop, sim.time_s)
            if run.topics is not None:
                run.topics.gait_sample(sim.time_s, _targets_output(sim_loop))

        def on_physics_step(outputs):
            delivered = []
            frame = None
            for pub in outputs.publications:
                if pub.kind == IMU:
                    delivered.append(pub.data)
                elif pub.kind == CAMERA:
                    frame = pub.data
            if run.topics is not None:
                run.topics.after_step(sim, delivered)
            if run.stepped(sim, frame):
                sim_loop.stop()
                return
            arrive()

        sim_loop.on_step = on_physics_step
        arrive()
        while not sim_loop.finished:
            sim_loop.tick()
        run.finish()
    finally:
        sim_loop.close()


def _targets_output(sim_loop):
    # The joint targets sim_node applies at its present, as a GaitOutput without a gait.
    from snake_gait.generator import GaitOutput
    sim = sim_loop.sim
    if sim_loop.follower.active:
        pos, vel = sim_loop.follower.targets(sim.time_s)
    else:
        pos, vel = np.array(sim._targets), np.array(sim._target_vel)
    nan = math.nan
    return GaitOutput(names=sim.joint_names, positions=pos, velocities=vel, phase=nan,
                      omega=nan, alpha=nan, gamma=nan, correction=nan, correction_g=nan,
                      correction_h=nan, caterpillar_weight=nan, flags=frozenset())


def _idle_output(sim):
    from snake_gait.generator import GaitOutput
    n = len(sim.joint_names)
    return GaitOutput(names=sim.joint_names, positions=np.zeros(n), velocities=np.zeros(n),
                      phase=0.0, omega=0.0, alpha=0.0, gamma=0.0, correction=0.0,
                      correction_g=0.0, correction_h=0.0, caterpillar_weight=0.0,
                      flags=frozenset())
