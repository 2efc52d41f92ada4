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
snake-gait-demo: plot the gait's joint targets and the head angle with and without correction.

Pure gait, no simulation: the head angle is that of an ideal wheeled serpenoid whose body
follows its own path (the kinematic oracle in snake_gait.generator). Writes gait_demo.png
and gait_demo.json into --out.
"""

import json
import math
import os
import sys

import numpy as np

from snake_common.cli_support import ArgumentParser, make_dirs, number, parse_args, positive
from snake_common.cli_support import run_main
from snake_gait.generator import GaitGenerator, ideal_head_angle
from snake_gait.params import GaitParams, OMEGA_MAX_RAD_S

MODES: tuple[tuple[str, dict[str, float]], ...] = (
    ('off', {}), ('fixed', {'correction_gain': 1.0, 'correction_phase': 8.28}),
    ('kinematic', {}))


def mode_label(mode: str, extra: dict[str, float]) -> str:
    """Return a legend entry for a correction mode: 'fixed (g = 1, h = 8.28)'."""
    if not extra:
        return 'off (no correction)' if mode == 'off' else mode
    return f"{mode} (g = {extra['correction_gain']:g}, h = {extra['correction_phase']:g})"


MAX_DURATION_S = 600.0   # 120,000 steps of 5 ms per mode: a plot, not a data set


def simulate(mode, extra, omega, a, duration_s, dt):
    """Return (t, positions, head angle) for one correction mode, in s, rad, rad."""
    p = GaitParams.from_winding(a=a, omega=omega, head_correction=mode, **extra)
    gen = GaitGenerator(p)
    n = int(round(duration_s / dt))
    t = np.arange(1, n + 1) * dt
    pos = np.empty((n, 2 * p.n_joints))
    head = np.empty(n)
    for i in range(n):
        out = gen.step(dt)
        pos[i] = out.positions
        head[i] = ideal_head_angle(out.positions[0], out.phase, out.alpha, p.beta_rad)
    return t, pos, head


def main(argv=None):
    """Run snake-gait-demo; returns 0, 2 for a bad argument, 1 if the output fails."""
    return run_main('snake-gait-demo', _main, argv)


def _main(argv):
    parser = ArgumentParser(prog='snake-gait-demo', description=__doc__.split('\n')[1])
    parser.add_argument('--omega', type=number(-OMEGA_MAX_RAD_S, OMEGA_MAX_RAD_S, 'rad/s'),
                        default=1.25 * math.pi, help='rad/s')
    parser.add_argument('--winding-deg', type=number(0.0, 90.0, 'deg', low_open=True,
                                                     high_open=True),
                        default=60.0, help='winding angle a, deg')
    parser.add_argument('--duration-s', dest='duration', type=positive(float, MAX_DURATION_S, 's'),
                        default=8.0,
                        help=f's (at most {MAX_DURATION_S:g})')
    parser.add_argument('--out', default='results', help='output folder')
    args = parse_args(parser, argv)
    try:
        GaitParams.from_winding(a=math.radians(args.winding_deg), omega=args.omega)
    except ValueError as e:
        parser.error(f'--winding-deg {args.winding_deg:g} is not allowed here: {e}')
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    make_dirs(args.out)
    a = math.radians(args.winding_deg)
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    summary = {}
    for mode, extra in MODES:
        t, pos, head = simulate(mode, extra, args.omega, a, args.duration, 0.005)
        steady = t > args.duration / 2
        summary[mode] = {'head_angle_peak_deg': float(np.degrees(np.abs(head[steady]).max())),
                         'joint_1_peak_deg': float(np.degrees(np.abs(pos[steady, 0]).max()))}
        axes[1].plot(t, np.degrees(head), label=mode_label(mode, extra))
        if mode == 'kinematic':
            for k in range(pos.shape[1] // 2):
                axes[0].plot(t, np.degrees(pos[:, k]), lw=1, label=f'joint {k + 1}')
    axes[0].set_ylabel('yaw target, deg (kinematic correction)')
    # The legends sit right of the axes, on no curve.
    axes[0].legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    axes[1].set_ylabel('ideal head yaw, deg')
    axes[1].set_xlabel('time, s')
    axes[1].legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.suptitle(f'serpenoid gait, a = {args.winding_deg:g} deg, omega = {args.omega:.3f} rad/s')
    fig.tight_layout()
    png = os.path.join(args.out, 'gait_demo.png')
    fig.savefig(png, dpi=110)
    with open(os.path.join(args.out, 'gait_demo.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    for mode, s in summary.items():
        sys.stdout.write(f'{mode:10s} head peak {s["head_angle_peak_deg"]:6.2f} deg, joint 1 '
                         f'peak {s["joint_1_peak_deg"]:6.2f} deg\n')
    sys.stdout.write(f'wrote {png}\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
