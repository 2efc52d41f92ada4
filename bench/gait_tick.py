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
Time per tick of gait_node's loop: 16 joints (n = 9) with the head correction on.

Prints median and p99 of one tick of gait_node's own loop (snake_gait.loop.GaitLoop: the
head IMU samples that arrived since the last tick, GaitLoop.imu, then GaitLoop.tick: the
watchdog, the samples' ages, the gait, the log rules) for the kinematic, tuned and feedback
modes and sidewinding, in steady state and during crossfades (of correction, of gait).
The IMU input is a 100 Hz gyro-only head IMU at 50 Hz ticks: two samples a tick, stamped
25 and 35 ms before it, no orientation (the tuned mode's heading hold and the feedback
mode's learning both run on them). Not measured: rclpy's own cost of taking the messages
and publishing joint_commands. Target: p99 < 100 us.
This VM's timing varies by up to 2x from one run to the next, so each case runs in ROUNDS
interleaved rounds and the median round is reported, with the worst round beside it.
"""

import math
import os
import sys
import time

import numpy as np

from snake_gait.loop import GaitLoop
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.params import GaitParams

TICKS = 2500   # 50 s of gait at 50 Hz: the crossfade case stays inside its 60 s blend
ROUNDS = 5
DT = 0.02


def imu_messages(i):
    """Return the tick's two gyro-only samples (with bias) as gait_node's imu() args."""
    now_s = i * DT
    out = []
    for age in (0.035, 0.025):
        sec, nanosec = divmod(int(round((now_s - age) * 1e9)), 10**9)
        out.append((sec, nanosec, None, 0.02 + 0.1 * math.sin((now_s - age) * 3.9), now_s))
    return out


def measure(params, sensors=False, switch=None):
    loop = GaitLoop(params, GaitNodeSettings(rate_hz=1.0 / DT))
    tick_ns = int(round(DT * 1e9))
    for i in range(1, 501):
        for args in imu_messages(i) if sensors else ():
            loop.imu(*args)
        loop.tick(i * tick_ns)
    if switch is not None:
        loop.set_params(params.replace(**switch))
    times = np.empty(TICKS)
    cpu = np.empty(TICKS)
    for k in range(TICKS):
        i = 501 + k
        messages = imu_messages(i) if sensors else ()
        c0 = time.thread_time_ns()
        t0 = time.perf_counter_ns()
        for args in messages:
            loop.imu(*args)
        loop.tick(i * tick_ns)
        times[k] = time.perf_counter_ns() - t0
        cpu[k] = time.thread_time_ns() - c0
    return (np.median(times) / 1e3, np.percentile(times, 99) / 1e3,
            np.percentile(cpu, 99) / 1e3)


def main():
    base = GaitParams.from_winding(a=math.pi / 3, omega=1.25 * math.pi)
    cases = [
        ('kinematic', base.replace(head_correction='kinematic'), False, None),
        ('tuned + heading hold', base.replace(head_correction='tuned'), True, None),
        ('feedback + gyro-only IMU', base.replace(head_correction='feedback'), True, None),
        ('sidewinding', base.replace(gait='sidewinding'), False, None),
        ('crossfade serpentine -> rolling', base.replace(transition_s=60.0), False,
         {'gait': 'rolling'}),
        ('crossfade kinematic -> feedback', base.replace(head_correction='kinematic',
                                                         transition_s=60.0), True,
         {'head_correction': 'feedback'}),
    ]
    print(f'gait_node loop (IMU samples + tick), 16 joints, {TICKS} ticks x {ROUNDS} rounds '
          f'each (python {sys.version.split()[0]}, numpy {np.__version__})')
    # name -> per round (median us, p99 us, CPU p99 us)
    rounds: dict[str, list[tuple[float, float, float]]] = {name: [] for name, *_ in cases}
    for _ in range(ROUNDS):
        for name, p, sensors, switch in cases:
            rounds[name].append(measure(p, sensors, switch))
    worst = 0.0
    for name, *_ in cases:
        med = float(np.median([r[0] for r in rounds[name]]))
        p99s = [r[1] for r in rounds[name]]
        p99 = float(np.median(p99s))
        cpu = float(np.median([r[2] for r in rounds[name]]))
        worst = max(worst, p99)
        print(f'  {name:34s} median {med:6.1f} us   p99 {p99:6.1f} us (worst round '
              f'{max(p99s):6.1f} us; p99 of CPU time {cpu:6.1f} us)')
    load = os.getloadavg()[0]
    print(f'largest p99 {worst:.1f} us (target < 100 us): {"met" if worst < 100 else "MISSED"}'
          f' (load average {load:.1f} on {os.cpu_count()} cores; on a loaded machine the '
          "wall-clock p99 measures preemption: the CPU-time p99 is the code's own)")


if __name__ == '__main__':
    main()
