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
Benchmark: the snake behind controller_manager against the direct path, through the launch file.

    source /opt/ros/jazzy/setup.bash && source /opt/ros/jazzy/loopback.sh
    make test-ros   # or colcon build: snake_robot installed in build/ros_ws
    source build/ros_ws/install/setup.bash
    python3 bench/ros2_control_path.py [--modes off,tuned,feedback]
        [--paths direct,trajectory,forward] [--warmup-s 20] [--measure-s 12] [--sim-time]
        [--update-rate HZ] [--domain-id N] [--repeats N] [--out bench_out/ros2_control]
        [--json FILE]

Each run is `ros2 launch snake_robot sim.launch.py rviz:=false teleop:=false joy:=false
ros2_control:=<false|true> ros2_control_stream:=<trajectory|forward> use_sim_time:=<false|true>`
(the path a user runs: sim_node in real time, every node on the system clock, or on /clock
with --sim-time; gait_node at 50 Hz; with ros2_control, ros2_control_node
with TopicBasedSystem and the spawners; the gait's stream goes to gait_trajectory_controller
(path trajectory) or to the forward position and velocity controllers (path forward)) with
a params_file of config/snake.yaml plus the thesis gait (alpha 41.04 deg, omega 1.25 pi
rad/s), the run's head_correction, no watchdog, and sim_node's report (no camera, flat
scene, report_warmup_s, run_duration_s). Figures: the head yaw rate (10 Hz low-passed peak,
deg/s) and the speed (m/s) from sim_node's report.json (simulator ground truth: the robot
has no such sensor), the correction ratio x = off / mode in the same path; and, through
controller_manager, the effective command delay and the command error (DelayProbe): each
command the hardware sent on joint_commands (stamped in sim time by the controller_manager's
update) against the gait's target for that time (gait/joint_commands, stamped at its tick,
moved along its velocities). Real time on a shared machine: the figures depend on its load.
Prints the table; asserts nothing.
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import yaml

THESIS_ALPHA_RAD = math.radians(41.04)
THESIS_OMEGA_RAD_S = 1.25 * math.pi
MODES = ('off', 'tuned', 'feedback')
PATHS = ('direct', 'trajectory', 'forward')


def _params_file(path, mode, report_path, warmup_s, measure_s):
    from ament_index_python.packages import get_package_share_directory
    share = get_package_share_directory('snake_robot')
    with open(os.path.join(share, 'config', 'snake.yaml')) as f:
        data = yaml.safe_load(f)
    gait = data.setdefault('/**/gait_node', {}).setdefault('ros__parameters', {})
    gait.update({'alpha': THESIS_ALPHA_RAD, 'omega': THESIS_OMEGA_RAD_S,
                 'head_correction': mode, 'command_timeout_s': 0.0})
    data['/**/sim_node'] = {'ros__parameters': {
        'camera_enabled': False, 'scene': 'flat', 'command_timeout_s': 0.0,
        'report_path': report_path, 'report_warmup_s': float(warmup_s),
        'run_duration_s': float(warmup_s + measure_s)}}
    with open(path, 'w') as f:
        yaml.safe_dump(data, f)
    return path


class DelayProbe:
    """
    gait/joint_commands against the hardware's joint_commands: the effective command delay.

    For each command the hardware sent (stamped t), the gait's target for t is the newest
    tick stamped at or before t, moved along its velocities to t (as sim_node follows a
    command); the delay d is the least-squares fit of hardware = gait target at (t - d) over
    the joints. The forward stream sends a tick's positions unchanged, so there d is the time
    from the tick to the update that took it; the trajectory stream sends what the
    controller sampled for its update, so d is about 0 when it is right.
    """

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('ros2_control_delay_probe', context=self.context)
        self.ticks = []         # (stamp s, arrival s, {name: (position, velocity)})
        self.sent = []          # (stamp s, arrival s, {name: position})
        qos = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(JointState, '/snake/gait/joint_commands',
                                      self._on_gait, qos)
        self.node.create_subscription(JointState, '/snake/joint_commands', self._on_hw, qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    @property
    def copies(self):
        return len(self.sent)

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    @staticmethod
    def _stamp(msg):
        return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

    def _on_gait(self, msg):
        if len(msg.velocity) == len(msg.position) == len(msg.name):
            self.ticks.append((self._stamp(msg), time.monotonic(),
                               dict(zip(msg.name, zip(msg.position, msg.velocity)))))

    def _on_hw(self, msg):
        if len(msg.position) == len(msg.name):
            self.sent.append((self._stamp(msg), time.monotonic(),
                              dict(zip(msg.name, msg.position))))

    @property
    def delays(self):
        """Return [(delay s, RMS error rad against the gait's target)] of every command."""
        import bisect
        from snake_gait.ros2_control import stream_error
        stamps = [t[0] for t in self.ticks]
        out = []
        for t, _arrival, pos in self.sent:
            i = bisect.bisect_right(stamps, t + 1e-9) - 1
            if 1 <= i < len(self.ticks) - 1:          # inside the gait's stream, not its ends
                e = stream_error(self.ticks[i][0], self.ticks[i][2], t, pos)
                if e is not None:
                    out.append(e)
        return out

    def close(self):
        import rclpy
        self._stop.set()
        self._thread.join(2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _stop(proc, timeout_s=30.0):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _controllers_file(path, update_rate):
    from ament_index_python.packages import get_package_share_directory
    share = get_package_share_directory('snake_robot')
    with open(os.path.join(share, 'config', 'ros2_controllers.yaml')) as f:
        data = yaml.safe_load(f)
    data['/**/controller_manager']['ros__parameters']['update_rate'] = int(update_rate)
    with open(path, 'w') as f:
        yaml.safe_dump(data, f, sort_keys=False)
    return path


def run(path, mode, out_dir, warmup_s, measure_s, update_rate=None, sim_time=False):
    """Run one launch; return (report dict, delays list or None, copies sent)."""
    os.makedirs(out_dir, exist_ok=True)
    report = os.path.abspath(os.path.join(out_dir, 'report.json'))
    if os.path.exists(report):
        os.remove(report)
    params = _params_file(os.path.join(out_dir, 'params.yaml'), mode, report, warmup_s,
                          measure_s)
    cmd = ['ros2', 'launch', 'snake_robot', 'sim.launch.py', 'rviz:=false', 'teleop:=false',
           'joy:=false', f'ros2_control:={"false" if path == "direct" else "true"}',
           f'params_file:={params}']
    if path != 'direct':
        cmd.append(f'ros2_control_stream:={path}')
    # Every path on the same clock (sim.launch.py's default differs with ros2_control).
    cmd.append(f'use_sim_time:={"true" if sim_time else "false"}')
    if update_rate and path != 'direct':
        cmd.append('controllers_file:=' + _controllers_file(
            os.path.join(out_dir, 'controllers.yaml'), update_rate))
    log = open(os.path.join(out_dir, 'launch.log'), 'w')
    probe = None if path == 'direct' else DelayProbe()
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 90.0 + 3.0 * (warmup_s + measure_s)
        while not os.path.exists(report):
            if proc.poll() is not None:
                raise RuntimeError(f'the launch exited with {proc.returncode}: see {log.name}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'no report in time: see {log.name}')
            time.sleep(0.2)
        time.sleep(0.5)
        with open(report) as f:
            data = json.load(f)
    finally:
        _stop(proc)
        log.close()
        if probe is not None:
            probe.close()
    if probe is None:
        return data, None, 0
    return data, probe.delays, probe.copies


def _stats_ms(values):
    v = sorted(values)
    if not v:
        return 'none matched'

    def pct(q):
        return 1e3 * v[min(len(v) - 1, int(q * len(v)))]
    return (f'mean {1e3 * sum(v) / len(v):.1f}, p5 {pct(0.05):.1f}, median {pct(0.5):.1f}, '
            f'p95 {pct(0.95):.1f}, max {1e3 * v[-1]:.1f} (n {len(v)})')


def _quantiles(values):
    v = sorted(values)
    if not v:
        return None
    return {'median': v[len(v) // 2], 'p95': v[min(len(v) - 1, int(0.95 * len(v)))],
            'n': len(v)}


def _git_revision():
    try:
        out = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True,
                             text=True, timeout=10, cwd=os.path.dirname(os.path.abspath(
                                 __file__)))
    except OSError:
        return None
    return out.stdout.strip() or None


def main(argv=None):
    """Run the paths and modes; print the table; return 0, or 1 if a run failed."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--modes', default=','.join(MODES))
    ap.add_argument('--paths', default=','.join(PATHS))
    ap.add_argument('--warmup-s', dest='warmup', type=float, default=20.0)
    ap.add_argument('--measure-s', dest='measure', type=float, default=12.0)
    ap.add_argument('--update-rate', type=float, default=None,
                    help="controller_manager's update_rate, Hz (default: the controllers file's)")
    ap.add_argument('--sim-time', action='store_true',
                    help='use_sim_time:=true: every node on /clock; default: the system clock, '
                    'as on the robot (sim_node maps the stamps onto simulation time)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS_DOMAIN_ID of the runs (default: the environment)')
    ap.add_argument('--repeats', type=int, default=1,
                    help='rounds of every path and mode; the table gives the median peak')
    ap.add_argument('--out', default='bench_out/ros2_control')
    ap.add_argument('--json', default=None,
                    help='where to write the figures as JSON (default: OUT/summary.json; '
                    'snake-results renders docs/results/ros2_control_path.json)')
    args = ap.parse_args(argv)
    if args.domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    modes = [m for m in args.modes.split(',') if m]
    paths = [p for p in args.paths.split(',') if p]
    runs: dict[tuple[str, str], list[tuple[float, float]]] = {}
    rows: list[dict] = []
    load_start = os.getloadavg()
    revision = _git_revision()    # of what runs (the installed build's source, if the same)
    print(f'sim.launch.py in real time on {"/clock" if args.sim_time else "the system clock"}, '
          f'thesis gait, {args.warmup:g} s warm-up then '
          f'{args.measure:g} s measured (sim time), controller_manager update_rate '
          f'{args.update_rate or "of config/ros2_controllers.yaml"}, ROS_DOMAIN_ID '
          f'{os.environ.get("ROS_DOMAIN_ID", "0")}', flush=True)
    # Rounds of every path and mode, so that a change of the machine's load falls on all.
    for rep, path, mode in [(r, p, m) for r in range(args.repeats) for p in paths
                            for m in modes]:
        t0 = time.monotonic()
        for attempt in range(2):
            try:
                data, delays, copies = run(path, mode,
                                           os.path.join(args.out, f'{path}{rep or ""}', mode),
                                           args.warmup, args.measure, args.update_rate,
                                           args.sim_time)
            except RuntimeError as e:
                print(f'  {path} {mode}: FAILED: {e}', flush=True)
                return 1
            if data['head_yaw_rate_deg_s']['peak'] is not None:
                break
            # No whole cycle in the window: the gait never reached sim_node (seen once in
            # about 40 runs on a loaded machine). Said, and run once more.
            print(f'  {path} {mode}: no gait cycle measured (report window '
                  f'{data.get("window")}); {"again" if not attempt else "giving up"}',
                  flush=True)
        else:
            return 1
        peak = data['head_yaw_rate_deg_s']['peak']
        speed = data['speed_m_s']
        runs.setdefault((path, mode), []).append((peak, speed))
        rows.append({'path': path, 'mode': mode, 'repeat': rep, 'peak_deg_s': peak,
                     'speed_m_s': speed,
                     'real_time_factor': data.get('real_time_factor'),
                     'delay_s': _quantiles([d[0] for d in delays or ()]),
                     'error_rad': _quantiles([d[1] for d in delays or ()])})
        line = (f'  {path:12s} {mode:8s} peak {peak:7.2f} deg/s  speed {speed:.4f} m/s  '
                f'rtf {data.get("real_time_factor") or 0:.2f}  '
                f'({time.monotonic() - t0:.0f} s wall)')
        if delays is not None:
            line += (f'\n      effective delay ms: {_stats_ms([d[0] for d in delays])}'
                     "\n      error against the gait's target, mrad: "
                     f'{_stats_ms([d[1] for d in delays])}; {copies} commands sent')
        print(line, flush=True)
    print('\n| path | mode | peak deg/s (10 Hz) | x off | speed m/s | ratio of x to direct '
          '| speed vs direct |')
    print('|---|---|---|---|---|---|---|')
    # Each cell: the run of median peak (of --repeats), its speed with it.
    results = {k: sorted(v)[len(v) // 2] for k, v in runs.items()}
    for path in paths:
        off = results.get((path, 'off'))
        for mode in modes:
            peak, speed = results[(path, mode)]
            x = off[0] / peak if off and peak else None
            direct = results.get(('direct', mode))
            dx = None
            if direct and path != 'direct' and results.get(('direct', 'off')) and x:
                dx = x / (results[('direct', 'off')][0] / direct[0])
            dv = (speed / direct[1] - 1.0) if direct and path != 'direct' else None
            print(f'| {path} | {mode} | {peak:.2f} | {x:.1f} | {speed:.4f} | '
                  f'{"" if dx is None else f"{100 * dx:.0f} %"} | '
                  f'{"" if dv is None else f"{100 * dv:+.1f} %"} |' if x else
                  f'| {path} | {mode} | {peak:.2f} | | {speed:.4f} | | |')
    summary = {'date': time.strftime('%Y-%m-%d'), 'revision': revision,
               'clock': '/clock' if args.sim_time else 'system', 'update_rate_hz':
               args.update_rate, 'warmup_s': args.warmup, 'measure_s': args.measure,
               'load_average': [round(x, 2) for x in (*load_start, *os.getloadavg())],
               'machine_cpus': os.cpu_count(), 'repeats': args.repeats, 'rows': rows}
    out = args.json or os.path.join(args.out, 'summary.json')
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, 'w') as f:
        json.dump(summary, f, indent=2)
    print(f'figures: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
