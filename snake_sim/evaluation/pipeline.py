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
The pipeline users run, measured: sim_node and gait_node as two processes over DDS.

    from snake_sim.evaluation.pipeline import PipelineRun, run_nodes, run_in_process
    run = PipelineRun(mode='tuned', profile='realistic', clock='lockstep')
    report = run_nodes(run, 'out/tuned', domain_id=61)   # report.json of sim_node
    same = run_in_process(run)                           # the in-process equivalent

run_nodes starts `python -m snake_sim.sim_node` and `python -m snake_gait.gait_node` (what
the sim_node and gait_node console scripts run) under namespace /snake with
config/snake.yaml, the profile's file and the run's settings as parameter files, on DDS
loopback with a private ROS_DOMAIN_ID; sim_node records the simulator's ground truth and
writes report.json when the run's sim time is over (report_path, run_duration_s). Clocks:
'lockstep' (sim-owned time: the simulation waits for each 50 Hz joint_commands, gait_node
uses /clock, figures repeat run to run) and 'real_time' (both on the wall clock, as on the
robot). run_in_process runs the same gait and simulation in one process with
run_episode(pipeline=True) and the same metrics window (snake_sim.evaluation.metrics
.metrics_after_warmup). The child processes are stopped on every exit path: SIGINT to
their process groups, then SIGKILL after a timeout.
"""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

from snake_common.resources import config_path
from snake_common.validation import in_range, one_of
from snake_gait.params import GaitParams
from snake_sim.physics.params import profile_path, SimParams
import yaml

MODES = ('off', 'kinematic', 'tuned', 'feedback')
CLOCKS = ('lockstep', 'real_time')
PROFILES = ('ideal', 'realistic')
THESIS_ALPHA_RAD = 0.7163     # 41.04 deg: a = pi/3 at kn 1, 9 segments
THESIS_OMEGA_RAD_S = 3.927    # 1.25 pi
NAMESPACE = '/snake'
STOP_TIMEOUT_S = 5.0          # after SIGINT, before SIGKILL
START_TIMEOUT_S = 60.0        # wall time allowed beyond the run's own length


@dataclasses.dataclass(frozen=True)
class PipelineRun:
    """
    One benchmark run: a correction mode, a sensor profile, a clock, a gait and a length.

    mode: gait_node's head_correction; profile: 'ideal' (SimParams defaults) or a name in
    config/profiles; clock: 'lockstep' or 'real_time'; warmup_s: sim time before the
    metrics window opens, s; measure_s: sim time measured after it, s; alpha (rad), omega
    (rad/s): the gait; gait_overrides / sim_overrides: further gait_node / sim_node
    parameters as (name, value) pairs; command_period_s: the lockstep period (gait_node's
    1 / rate_hz); wire: '' (gait_node's joint_commands to sim_node) or a board's protocol
    name: the robot's path, gait_node -> driver_node -> a pty -> sim_node's board model
    (serial_port; real time only), at wire_baud (0: the protocol's default).
    """

    mode: str = 'off'
    profile: str = 'ideal'
    clock: str = 'lockstep'
    warmup_s: float = 20.0
    measure_s: float = 12.0
    alpha: float = THESIS_ALPHA_RAD
    omega: float = THESIS_OMEGA_RAD_S
    gait_overrides: tuple = ()
    sim_overrides: tuple = ()
    command_period_s: float = 0.02
    wire: str = ''
    wire_baud: int = 0

    def __post_init__(self):
        one_of('clock', self.clock, CLOCKS)
        if self.wire:
            one_of('wire', self.wire, ('ssc32', 'maestro', 'lsc', 'lx16a'))
            if self.clock != 'real_time':
                raise ValueError("wire needs clock = 'real_time' (the driver runs on wall "
                                 'time)')
        in_range('warmup_s', self.warmup_s, 0.0, 1e5, unit='s')
        in_range('measure_s', self.measure_s, 0.0, 1e5, low_open=True, unit='s')
        in_range('command_period_s', self.command_period_s, 0.001, 1.0, unit='s')
        if self.profile != 'ideal':
            profile_path(self.profile)   # FileNotFoundError naming where it looked

    @property
    def label(self):
        """Return a short name of the run, e.g. tuned-realistic-lockstep."""
        wire = f'-{self.wire}' if self.wire else ''
        return f'{self.mode}-{self.profile}-{self.clock}{wire}'

    @property
    def duration_s(self):
        """Return the sim time the run lasts, s."""
        return self.warmup_s + self.measure_s

    def gait_node_parameters(self):
        """Return gait_node's run parameters (on top of config/snake.yaml), a dict."""
        out = {'alpha': float(self.alpha), 'omega': float(self.omega), 'command_timeout_s': 0.0,
               'head_correction': self.mode,
               'rate_hz': 1.0 / self.command_period_s,
               'use_sim_time': self.clock == 'lockstep'}
        out.update(dict(self.gait_overrides))
        return out

    def sim_node_parameters(self, report_path):
        """Return sim_node's run parameters (on top of the profile), a dict."""
        lock = self.clock == 'lockstep'
        out = {'camera_enabled': False, 'scene': 'flat', 'lockstep': lock,
               'publish_clock': lock, 'real_time': not lock,
               'lockstep_period_s': float(self.command_period_s),
               'report_path': str(report_path), 'report_warmup_s': float(self.warmup_s),
               'run_duration_s': float(self.duration_s), 'command_timeout_s': 0.0}
        out.update(dict(self.sim_overrides))
        return out

    def sim_params(self):
        """Return the SimParams sim_node runs with (profile, overrides; no scene objects)."""
        fields = {f.name for f in dataclasses.fields(SimParams)}
        changes = {'n_segments': _shared_parameters().get('n_segments', 9)}
        changes.update({k: v for k, v in dict(self.sim_overrides).items() if k in fields})
        return SimParams.profile(self.profile, **changes)

    def gait_params(self):
        """Return the GaitParams gait_node runs with: config/snake.yaml plus this run's."""
        fields = {f.name for f in dataclasses.fields(GaitParams)}
        values = dict(_shared_parameters())
        values.update(_node_section('gait_node'))
        values.update(self.gait_node_parameters())
        return GaitParams(**{k: v for k, v in values.items() if k in fields})


def _load_snake_yaml():
    with open(config_path('snake.yaml')) as f:
        return yaml.safe_load(f) or {}


def _shared_parameters():
    return dict(_load_snake_yaml().get('/**', {}).get('ros__parameters', {}))


def _node_section(node):
    out = {}
    for key, section in _load_snake_yaml().items():
        if key != '/**' and key.split('/')[-1] == node:
            out.update(section.get('ros__parameters', {}))
    return out


def _params_file(path, node, values):
    # A node-specific section: it outranks the files' /**/<node> sections, which a plain
    # -p name:=value (a /** override) would not.
    with open(path, 'w') as f:
        yaml.safe_dump({f'/**/{node}': {'ros__parameters': values}}, f)
    return path


def node_command(python, module, params_files, remaps=()):
    """Return the argv that runs module as a node under NAMESPACE with params_files."""
    cmd = [python, '-m', module, '--ros-args', '-r', f'__ns:={NAMESPACE}']
    for a, b in remaps:
        cmd += ['-r', f'{a}:={b}']
    for p in params_files:
        cmd += ['--params-file', str(p)]
    return cmd


def ros_environment(domain_id, base=None):
    """Return the environment of a run: a private domain id, DDS on loopback only."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(int(domain_id))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if 'FASTRTPS_DEFAULT_PROFILES_FILE' not in env:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = config_path('dds/fastdds_loopback.xml')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env['PYTHONUNBUFFERED'] = '1'
    return env


class Children:
    """Child processes started in their own process groups, stopped on every exit path."""

    def __init__(self, stop_timeout_s=STOP_TIMEOUT_S):
        """stop_timeout_s: how long SIGINT gets before SIGKILL, s."""
        self.procs = []
        self.stop_timeout_s = stop_timeout_s

    def start(self, argv, log_path, env):
        """Start argv with stdout and stderr to log_path; return the Popen."""
        log = open(log_path, 'w')
        try:
            proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env,
                                    start_new_session=True)
        finally:
            log.close()
        self.procs.append(proc)
        return proc

    def stop(self):
        """SIGINT every child still running, wait, SIGKILL what is left; reap them all."""
        live = [p for p in self.procs if p.poll() is None]
        for p in live:
            _signal_group(p, signal.SIGINT)
        deadline = time.monotonic() + self.stop_timeout_s
        for p in live:
            try:
                p.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                _signal_group(p, signal.SIGKILL)
                p.wait()
        for p in live:   # the group may hold helpers the child started
            _signal_group(p, signal.SIGKILL)
        self.procs = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def _signal_group(proc, sig):
    try:
        os.killpg(proc.pid, sig)   # the child's own group (start_new_session): only ours
    except ProcessLookupError:
        pass


def run_nodes(run, out_dir, *, domain_id, python=None, env=None, timeout_s=None):
    """
    Run sim_node and gait_node for run (a PipelineRun); return sim_node's report dict.

    out_dir gets report.json, the parameter files and each node's log. domain_id: the
    ROS_DOMAIN_ID of this run (private: no other run may share it at the same time).
    python: the interpreter (default: this one). timeout_s: wall time allowed (default: the
    run's sim time plus START_TIMEOUT_S in lockstep, twice it in real time). Raises
    RuntimeError, naming the log, when a node exits early or the report does not come.
    """
    python = python or sys.executable
    os.makedirs(out_dir, exist_ok=True)
    report_path = os.path.abspath(os.path.join(out_dir, 'report.json'))
    if os.path.exists(report_path):
        os.remove(report_path)
    sim_files = [config_path('snake.yaml')]
    if run.profile != 'ideal':
        sim_files.append(profile_path(run.profile))
    sim_values = run.sim_node_parameters(report_path)
    tty = os.path.abspath(os.path.join(out_dir, 'tty_board'))
    if run.wire:
        sim_values.update(serial_port=tty, serial_protocol=run.wire,
                          serial_baud=int(run.wire_baud))
    sim_files.append(_params_file(os.path.join(out_dir, 'sim_node.params.yaml'), 'sim_node',
                                  sim_values))
    gait_files = [config_path('snake.yaml'),
                  _params_file(os.path.join(out_dir, 'gait_node.params.yaml'), 'gait_node',
                               run.gait_node_parameters())]
    env = ros_environment(domain_id, env)
    if timeout_s is None:
        timeout_s = START_TIMEOUT_S + run.duration_s * (1.0 if run.clock == 'lockstep' else 2.0)
    logs = {n: os.path.join(out_dir, f'{n}.log')
            for n in ('sim_node', 'gait_node', 'driver_node')}
    with Children() as children:
        # Behind the serial line sim_node's joint_states are the simulation's, not the
        # robot's: out of the driver's way, as hil.launch.py does.
        sim = children.start(node_command(python, 'snake_sim.sim_node', sim_files,
                                          [('joint_states', 'sim/joint_states')] if run.wire
                                          else ()),
                             logs['sim_node'], env)
        procs = [('sim_node', sim)]
        if run.wire:
            # The driver compensates the servo class the in-process path's chain would
            # (actuation_servo_class), so that the two paths run the same chain.
            drv = {'port': tty, 'protocol': run.wire, 'autostart': True,
                   'command_timeout_s': 0.0,
                   'servo_class': dict(run.sim_overrides).get('actuation_servo_class',
                                                              'none')}
            if run.wire_baud:
                drv['baud'] = int(run.wire_baud)
            drv_files = [config_path('snake.yaml'),
                         _params_file(os.path.join(out_dir, 'driver_node.params.yaml'),
                                      'driver_node', drv)]
            procs.append(('driver_node', children.start(
                node_command(python, 'snake_driver.driver_node', drv_files),
                logs['driver_node'], env)))
        gait = children.start(node_command(python, 'snake_gait.gait_node', gait_files),
                              logs['gait_node'], env)
        procs.append(('gait_node', gait))
        deadline = time.monotonic() + timeout_s
        while not os.path.exists(report_path):
            for name, proc in procs:
                if proc.poll() is not None:
                    raise RuntimeError(f'{name} exited with {proc.returncode} before the end '
                                       f'of the run: see {logs[name]}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'no report after {timeout_s:.0f} s of wall time: see '
                                   f'{logs["sim_node"]} and {logs["gait_node"]}')
            time.sleep(0.1)
        _wait_complete(report_path)
    with open(report_path) as f:
        return json.load(f)


def _wait_complete(path, timeout_s=5.0):
    # The node writes the file in one go, but it may still be mid-write when it appears.
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with open(path) as f:
                json.load(f)
            return
        except ValueError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)


def run_in_process(run):
    """Return the metrics dict of run's in-process equivalent (run_episode, pipeline=True)."""
    from snake_sim.evaluation.episode import run_episode
    from snake_sim.evaluation.metrics import metrics_after_warmup
    sp = run.sim_params()
    node = dict(run.sim_overrides)
    extrapolation = node.get('command_extrapolation_s', 0.05)
    actuation = {k: node[k] for k in ('actuation', 'actuation_phase_s', 'actuation_baud',
                                      'actuation_servo_class', 'actuation_pulse_phase_s')
                 if k in node}

    def metrics(series, frames, frame_times):
        return metrics_after_warmup(series, run.warmup_s, sp.body_length_m,
                                    sp.physics_rate_hz)

    res = run_episode(run.gait_params(), sp, run.duration_s, pipeline=True,
                      command_rate_hz=1.0 / run.command_period_s,
                      command_extrapolation_s=extrapolation, metrics_fn=metrics, **actuation)
    return res.metrics


# Figures of the summary: (label, metrics key path).
SUMMARY_FIGURES = (('peak', ('head_yaw_rate_deg_s', 'peak')),
                   ('peak_unfiltered', ('head_yaw_rate_deg_s', 'peak_unfiltered')),
                   ('rms', ('head_yaw_rate_deg_s', 'rms')))


def _figure(metrics, path):
    node = metrics
    for part in path:
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return node


def summarize(rows):
    """
    Return the summary of finished runs: rows is a list of (PipelineRun, path, metrics).

    path: 'nodes' or 'in_process'. Each entry gets the peak (10 Hz low-passed), unfiltered
    peak and RMS of the head yaw rate (deg/s), and their ratios against mode 'off' with
    the same path, profile and clock (off / this: 20.0 means a twentieth of off's figure).
    """
    off = {}
    for run, path, m in rows:
        if run.mode == 'off':
            off[(path, run.profile, run.clock)] = m
    out = []
    for run, path, m in rows:
        entry = {'mode': run.mode, 'profile': run.profile, 'clock': run.clock, 'path': path,
                 'label': run.label, 'warmup_s': run.warmup_s, 'measure_s': run.measure_s,
                 'cycles': _figure(m, ('window', 'cycles')),
                 'heading_drift_deg_per_cycle': m.get('heading_drift_deg_per_cycle'),
                 'wall_time_s': m.get('wall_time_s')}
        base = off.get((path, run.profile, run.clock))
        for name, key in SUMMARY_FIGURES:
            v = _figure(m, key)
            entry[name] = v
            b = None if base is None else _figure(base, key)
            entry[f'{name}_ratio'] = (b / v) if (b is not None and v) else None
        out.append(entry)
    return out


def markdown_table(entries):
    """Return the summary as a markdown table (deg/s; ratios against off as 'x')."""
    def num(v, fmt):
        return '-' if v is None else format(v, fmt)
    lines = ['| path | clock | profile | mode | peak deg/s | x off | peak unfiltered | x off '
             '| RMS deg/s | x off |', '|---|---|---|---|---|---|---|---|---|---|']
    for e in entries:
        lines.append(
            f"| {e['path']} | {e['clock']} | {e['profile']} | {e['mode']} "
            f"| {num(e['peak'], '.1f')} | {num(e['peak_ratio'], '.1f')} "
            f"| {num(e['peak_unfiltered'], '.1f')} | {num(e['peak_unfiltered_ratio'], '.1f')} "
            f"| {num(e['rms'], '.1f')} | {num(e['rms_ratio'], '.1f')} |")
    return '\n'.join(lines) + '\n'
