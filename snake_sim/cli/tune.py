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
snake-tune: find the head correction (g, h) for a gait, or a whole table of them.

    snake-tune --omega 3.927                     # the thesis gait (a = 60 deg, Kn = 1, n = 9)
    snake-tune --alpha-deg 30 --omega 2.0 --backend quasistatic
    snake-tune --table --third --turning --n-segments 12 --out my_table.yaml
    snake-tune --third --out config/head_correction_table.yaml
    snake-tune --evaluate --out config/head_correction_table.yaml

One gait: prints the runs and the result. --table: tunes every (alpha, omega) of the grid
(rows alpha, from --windings-deg or --alphas-deg; columns omega) and writes the YAML table
the gait node's tuned mode reads. --third adds the third-harmonic term (third_k, third_h) of
every cell, with the cell's (g, h); --turning the turning term (turn_k, turn_h), on the
turning gait (--gamma-deg, default 10), with the cell's other terms. Given with --table they
run in the same command, cell by cell; alone they add the term to the table in --out. Each
cell is seeded on its own (the kinematic (g, h); a harmonic term from one run without it), so
the cells run in parallel (--jobs, default all cores) and the table does not depend on
--jobs. --evaluate re-measures each cell of a table with the current code. The table file
records the robot (SimParams), the gait, the tuner settings, package versions, the git
revision and the command line.
"""

import argparse
import dataclasses
import datetime
import math
import os
import signal
import sys
import threading
import time

import numpy as np

from snake_common.cli_support import ArgumentParser, finite, in_degrees, make_dirs, number
from snake_common.cli_support import run_main
from snake_gait import serpenoid
from snake_gait.adaptive import CorrectionTable, TABLE_NAME
from snake_gait.correction_tables import read_table
from snake_gait.params import GaitParams
from snake_sim.tuning import tune
import yaml

DEFAULT_WINDINGS_DEG = (30.0, 45.0, 60.0)
DEFAULT_OMEGAS = (0.5 * math.pi, 0.75 * math.pi, math.pi, 1.25 * math.pi, 1.5 * math.pi)


def _floats(text):
    try:
        values = [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a comma-separated list of numbers')
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'{text!r}: need finite numbers')
    return values


def _grid(text):
    """Parse a table axis: finite numbers, each magnitude once (the grid must increase)."""
    values = _floats(text)
    mags = sorted(abs(v) for v in values)
    if any(b == a for a, b in zip(mags, mags[1:])):
        raise argparse.ArgumentTypeError(f'{text!r}: a grid needs distinct values (each '
                                         'magnitude once)')
    return values


def _sim_overrides(text):
    """Parse --sim 'spacing_m=0.12,segment_mass_kg=0.3' into a dict of SimParams fields."""
    from snake_sim.physics.params import SimParams
    fields = {f.name: f for f in dataclasses.fields(SimParams)}
    out = {}
    for item in (t for t in text.split(',') if t.strip()):
        name, sep, value = item.partition('=')
        name = name.strip()
        if not sep or name not in fields or name == 'n_segments':
            raise argparse.ArgumentTypeError(
                f'{item!r}: expected NAME=VALUE with NAME a SimParams field other than '
                'n_segments (see docs/simulation.md)')
        try:
            out[name] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise argparse.ArgumentTypeError(f'{item!r}: {value!r} is not a value')
    return out


_DEGREE_OPTIONS = {'alpha': 'alpha (from --alpha-deg, --winding-deg or --alphas-deg)'}


def build_parser():
    # Imported here, not at the top: spawned tuning workers import this module first, and
    # every import there widens the window in which a Ctrl-C can reach a half-started worker.
    from snake_sim.physics.params import ACTUATIONS
    ap = ArgumentParser(prog='snake-tune', description=__doc__.split('\n')[1],
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        epilog='\n'.join(__doc__.split('\n')[2:]))
    shape = ap.add_mutually_exclusive_group()
    shape.add_argument('--winding-deg', type=finite, help='winding angle a, deg (default 60)')
    shape.add_argument('--alpha-deg', type=finite, help='joint amplitude alpha, deg')
    ap.add_argument('--kn', type=finite, default=1.0, help='body waves (default 1)')
    ap.add_argument('--n-segments', type=int, default=9)
    ap.add_argument('--omega', type=finite, default=1.25 * math.pi, help='rad/s (default 1.25 pi)')
    ap.add_argument('--backend', choices=('pybullet', 'quasistatic', 'kinematic'),
                    default='pybullet')
    ap.add_argument('--ground', choices=('wheels', 'isotropic'), default='wheels',
                    help='pybullet ground model')
    ap.add_argument('--sim', type=_sim_overrides, default={},
                    help='robot geometry and model: SimParams fields, e.g. '
                         '"spacing_m=0.12,segment_mass_kg=0.3"')
    ap.add_argument('--max-runs', type=int, default=tune.TunerSettings.max_runs,
                    help='simulation runs for (g, h) per gait or cell (default %(default)s)')
    ap.add_argument('--harmonic-max-runs', type=int,
                    default=tune.TunerSettings.harmonic_max_runs,
                    help='runs per harmonic term per cell (default %(default)s)')
    ap.add_argument('--cycles', type=number(1.0, 50.0), default=tune.TunerSettings.cycles,
                    help='steady cycles per run (default %(default)s)')
    ap.add_argument('--pipeline', action='store_true',
                    help='tune through the in-process equivalent of the ROS pipeline (gait '
                         'commands at 50 Hz, the servos following them, the --sim sensor '
                         'model) instead of the gait stepped at the physics rate')
    ap.add_argument('--actuation', default='ideal', choices=ACTUATIONS,
                    help="with --pipeline: the command path, 'ideal' (default) or a servo "
                         "board through the driver's own chain and link (use --sim "
                         "servo_profile=... for its servos): a table for the robot's path")
    ap.add_argument('--baud', type=number(0, 10**7, kind=int), default=0,
                    help="--actuation's line speed, bit/s (default 0: the board's own)")
    ap.add_argument('--jobs', type=int, default=0,
                    help='simulations in parallel (processes; default: all cores)')
    ap.add_argument('--table', action='store_true', help='tune a grid of alpha and omega')
    ap.add_argument('--windings-deg', type=_grid, default=list(DEFAULT_WINDINGS_DEG),
                    help='winding angles a of the grid rows, deg (default 30,45,60)')
    ap.add_argument('--alphas-deg', type=_grid, default=None,
                    help='joint amplitudes of the grid rows, deg (instead of --windings-deg)')
    ap.add_argument('--omegas', type=_grid, default=list(DEFAULT_OMEGAS), help='rad/s')
    ap.add_argument('--third', action='store_true',
                    help='tune the third-harmonic term of every cell (with --table: in the '
                         'same command; alone: add it to the table in --out)')
    ap.add_argument('--turning', action='store_true',
                    help='tune the turning term of every cell (at --gamma-deg), likewise')
    ap.add_argument('--gamma-deg', type=finite, default=10.0, help='gamma for --turning, deg')
    ap.add_argument('--evaluate', action='store_true',
                    help='re-measure the (g, h) of every cell of the table in --out with the '
                         'current code and store the per-cell metrics')
    ap.add_argument('--out', default='', help='table file (default config/%s)' % TABLE_NAME)
    ap.add_argument('--quiet', action='store_true', help='no per-run progress')
    return ap


def make_evaluator(args, gait):
    if args.backend == 'kinematic':
        return tune.kinematic_evaluator(gait)
    if args.backend == 'quasistatic':
        return tune.quasistatic_evaluator(gait)
    return tune.pybullet_evaluator(gait, sim_from(args), cycles=args.cycles,
                                   pipeline=args.pipeline, actuation=args.actuation,
                                   actuation_baud=args.baud)


def gait_for(args, alpha=None, omega=None):
    beta = serpenoid.beta_from_kn(args.kn, args.n_segments)
    if alpha is None:
        if args.alpha_deg is not None:
            alpha = math.radians(args.alpha_deg)
        else:
            alpha = serpenoid.alpha_from_winding(math.radians(args.winding_deg or 60.0), beta)
    return GaitParams(n_segments=args.n_segments, kn=args.kn, alpha=alpha,
                      omega=args.omega if omega is None else omega)


def tune_one(args, gait, seed=None, label=''):
    t0 = time.perf_counter()

    def progress(run, g, h, m):
        if not args.quiet:
            sys.stdout.write(f'{label}run {run:2d}: g = {g:.4f}  h = {h:.4f}  peak '
                             f'{m["peak"]:7.2f}  rms {m["rms"]:6.2f}  objective '
                             f'{m["objective"]:6.2f} deg/s\n')
            sys.stdout.flush()

    # A seed from a tuned neighbour is close already: start with a smaller simplex.
    step = (0.08, 0.35) if seed is None else (0.04, 0.15)
    res = tune.tune_gh(make_evaluator(args, gait), gait.beta_rad, seed=seed,
                       max_runs=args.max_runs, step=step, progress=progress)
    res.wall_s = time.perf_counter() - t0
    return res


def settings_from(args):
    """Return the TunerSettings the command line asks for."""
    return tune.TunerSettings(max_runs=args.max_runs, harmonic_max_runs=args.harmonic_max_runs,
                              cycles=args.cycles, turn_gamma_rad=math.radians(args.gamma_deg),
                              pipeline=args.pipeline, actuation=args.actuation,
                              actuation_baud=args.baud)


def sim_from(args):
    """Return the SimParams of the robot to tune (n_segments, ground, --sim overrides)."""
    from snake_sim.physics.params import SimParams
    return SimParams(**{'n_segments': args.n_segments, 'ground': args.ground, **args.sim})


def grid_alphas(args):
    """Return the table's alphas (rad): --alphas-deg, or the alphas of --windings-deg."""
    if args.alphas_deg:
        return sorted(math.radians(a) for a in args.alphas_deg)
    beta = serpenoid.beta_from_kn(args.kn, args.n_segments)
    return sorted(serpenoid.alpha_from_winding(math.radians(a), beta) for a in args.windings_deg)


def _progress(args, t0, terms):
    def progress(done, total, r):
        args.cells_done = (done, total)
        if args.quiet:
            return
        elapsed = time.perf_counter() - t0
        parts = []
        if 'g' in r:
            parts.append(f'g = {r["g"]:.4f} h = {r["h"]:.4f} peak {r["peak_deg_s"]:.2f}')
        for prefix in ('third', 'turn'):
            if f'{prefix}_k' in r:
                parts.append(f'{prefix} peak {r[f"{prefix}_peak_before_deg_s"]:.2f} -> '
                             f'{r[f"{prefix}_peak_after_deg_s"]:.2f}')
        eta = elapsed / done * (total - done)
        sys.stdout.write(f'[{done}/{total}] cell {tuple(r["index"])}: {", ".join(parts)} deg/s; '
                         f'{r["runs"]} runs, {r["wall_s"]:.0f} s (elapsed {elapsed:.0f} s, '
                         f'about {eta:.0f} s to go)\n')
        sys.stdout.flush()
    return progress


def _heartbeat(args, t0):
    def heartbeat(done, total, runs):
        if not args.quiet:
            sys.stdout.write(f'  ... {done}/{total} cells done, {runs} runs so far, '
                             f'{time.perf_counter() - t0:.0f} s\n')
            sys.stdout.flush()
    return heartbeat


def run_grid(args, terms, data=None, argv=None):
    """
    Tune terms ('gh', 'third', 'turn') on every cell, --jobs at a time; return the table dict.

    data: an existing table to add harmonic terms to (its grid, (g, h) and other terms are
    kept); None = a new table on the command line's grid.
    """
    settings = settings_from(args)
    sim = sim_from(args)
    if data is None:
        alphas = grid_alphas(args)
        omegas = sorted(abs(w) for w in args.omegas)
        base = {}
    else:
        alphas, omegas = data['alpha_rad'], data['omega_rad_s']
        base = data
    tasks = []
    for i, alpha in enumerate(alphas):
        for j, omega in enumerate(omegas):
            fixed: dict = {}
            # The table's keys g and h are the fields correction_gain and correction_phase.
            for key, name in (('g', 'correction_gain'), ('h', 'correction_phase'),
                              ('third_k',) * 2, ('third_h',) * 2, ('turn_k',) * 2,
                              ('turn_h',) * 2):
                if key in base:
                    fixed[name] = float(base[key][i][j])
            gait = GaitParams(n_segments=args.n_segments, kn=args.kn, alpha=alpha, omega=omega,
                              head_correction='fixed', **fixed)
            tasks.append(tune.CellTask((i, j), gait, sim, settings, tuple(terms)))
    jobs = args.jobs or os.cpu_count() or 1
    started = tune.provenance(argv)     # the revision and date the run starts from
    t0 = time.perf_counter()
    sys.stdout.write(f'tuning {"+".join(terms)} on {len(tasks)} cells ({len(alphas)} alphas x '
                     f'{len(omegas)} omegas), n_segments {args.n_segments}, kn {args.kn}, '
                     f'{jobs} job(s)\n')
    sys.stdout.flush()
    args.cells_done = (0, len(tasks))
    results = tune.run_cells(tasks, jobs=jobs, progress=_progress(args, t0, terms),
                             heartbeat=_heartbeat(args, t0))
    wall = round(time.perf_counter() - t0, 1)
    shape = (len(alphas), len(omegas))

    def grid(key, digits=5, dtype=float):
        arr = np.zeros(shape, dtype=dtype)
        for r in results:
            arr[tuple(r['index'])] = r[key]
        return arr.round(digits).tolist() if dtype is float else arr.tolist()

    beta = tasks[0].gait_params.beta_rad
    table = dict(base)
    if data is None:
        table.update({
            'generated_by': 'snake-tune --table',
            'date': datetime.date.today().isoformat(),
            'backend': 'pybullet',
            'ground': args.ground,
            'objective': 'L6 norm of the head yaw rate over steady cycles (snake_sim.tuning.tune)',
            'n_segments': args.n_segments,
            'kn': args.kn,
            'beta_rad': float(beta),
            'alpha_rad': [float(a) for a in alphas],
            'omega_rad_s': [float(w) for w in omegas],
        })
    if 'gh' in terms:
        g = np.array(grid('g', 9))
        h = np.array(grid('h', 9))
        table.update({
            'g': g.round(5).tolist(),
            # One branch of the periodic h, so interpolating between cells is meaningful.
            'h': tune.unwrap_grid(h, 2 * math.pi / beta).round(5).tolist(),
            'runs': grid('gh_runs', dtype=int),
            'peak_deg_s': grid('peak_deg_s', 3),
            'rms_deg_s': grid('rms_deg_s', 3),
            'objective_deg_s': grid('objective_deg_s', 4),
            'total_runs': int(np.sum(grid('gh_runs', dtype=int))),
        })
    for order, prefix in sorted(tune.HARMONICS.items(), reverse=True):
        if prefix not in terms:
            continue
        period = 2.0 * math.pi / (order * beta)
        if order == 2:
            table['turn_gamma_rad'] = settings.turn_gamma_rad
        table.update({
            f'{prefix}_k': grid(f'{prefix}_k'),
            f'{prefix}_h': tune.unwrap_grid(np.array(grid(f'{prefix}_h', 9)),
                                            period).round(5).tolist(),
            f'{prefix}_runs': grid(f'{prefix}_runs', dtype=int),
            f'{prefix}_peak_before_deg_s': grid(f'{prefix}_peak_before_deg_s', 3),
            f'{prefix}_peak_after_deg_s': grid(f'{prefix}_peak_after_deg_s', 3),
            f'{prefix}_total_runs': int(np.sum(grid(f'{prefix}_runs', dtype=int))),
        })
    table['wall_time_s'] = wall if data is None else table.get('wall_time_s')
    # Everything needed to regenerate the table: robot, gait, tuner, versions, command.
    table['sim_params'] = tune.sim_record(sim)
    table['gait'] = tune.gait_record(tasks[0].gait_params)
    record = {**started, 'terms': list(terms), 'jobs': jobs,
              'cells': len(tasks), 'runs': int(sum(r['runs'] for r in results)),
              'wall_time_s': wall,
              'cpu_time_s': round(float(sum(r['cpu_s'] for r in results)), 1),
              'load_average_at_end': [round(x, 2) for x in os.getloadavg()],
              'tuner': settings.as_dict(),
              'seeds': 'every cell on its own: (g, h) from the kinematic (1, kinematic_h), '
                       'each harmonic term from one run without it'}
    table['provenance'] = {**table.get('provenance', {}), '+'.join(terms): record}
    sys.stdout.write(f'{record["runs"]} runs on {len(tasks)} cells in {wall:.0f} s '
                     f'with {jobs} job(s) ({record["cpu_time_s"]:.0f} s of CPU; load average '
                     f'{record["load_average_at_end"][0]:.1f})\n')
    return table


def write_gait_result(path, gait, res, argv):
    """
    Write one gait's tuned (g, h) to path: a gait_node parameters file, with how it was found.

    gait_node loads it with --params-file (head_correction 'fixed' with this g, h); the gait
    it was tuned for, the figures measured and the provenance are comments (a ROS
    parameters file holds nodes only).
    """
    params = {'/**/gait_node': {'ros__parameters': {
        'head_correction': 'fixed', 'correction_gain': round(float(res.g), 5),
        'correction_phase': round(float(res.h), 5)}}}
    about = {'tuned_for': {'n_segments': gait.n_segments, 'kn': float(gait.kn),
                           'alpha_rad': float(gait.alpha), 'omega_rad_s': float(gait.omega)},
             'measured_deg_s': {k: round(float(res.metrics[k]), 4)
                                for k in ('peak', 'rms', 'objective') if k in res.metrics},
             'runs': int(res.runs), 'provenance': tune.provenance(argv)}
    notes = yaml.dump(about, Dumper=_PlainDumper, sort_keys=False, default_flow_style=None)
    with open(path, 'w') as f:
        f.write('# snake-tune for one gait: its head correction (g, h). Use it with\n'
                f'#   snake-sim --correction fixed --correction-gain {res.g:.5f} '
                f'--correction-phase {res.h:.5f}\n'
                '# or give this file to gait_node with --params-file (after\n'
                '# config/snake.yaml, so that it wins).\n#\n'
                + ''.join(f'# {line}\n' for line in notes.splitlines()))
        yaml.dump(params, f, Dumper=_PlainDumper, sort_keys=False, default_flow_style=False)


def write_table(path, table):
    """Write a table as YAML with a header saying what it is (whole or not at all)."""
    os.makedirs(os.path.dirname(path) or '.', exist_ok=True)
    part = path + '.part'
    try:
        with open(part, 'w') as f:
            f.write('# Head correction (g, h) over alpha (rows) and omega (columns), written '
                    'by\n# snake-tune --table (the harmonic terms by --third and --turning); '
                    'read by\n# the gait node in head_correction: tuned. provenance: how to '
                    'regenerate it.\n')
            yaml.dump(table, f, Dumper=_PlainDumper, sort_keys=False, default_flow_style=None,
                      width=99)
        os.replace(part, path)
    except BaseException:
        if os.path.exists(part):
            os.remove(part)
        raise


class _PlainDumper(yaml.SafeDumper):
    """A SafeDumper that writes repeated values out instead of as anchors and aliases."""

    def ignore_aliases(self, data):
        return True


def table_tuner(data):
    """Return the tuner settings (a dict) the table's (g, h) were tuned with ({} if unknown)."""
    for name, record in reversed(list((data.get('provenance') or {}).items())):
        if 'gh' in name.split('+') and 'tuner' in record:
            return dict(record['tuner'])
    return {}


def evaluate_table(args, path, argv=None):
    """Re-measure every cell's (g, h) with the current code; store the per-cell metrics."""
    data = read_table(path)
    recorded = table_tuner(data)
    args.cycles = float(recorded.get('cycles', args.cycles))
    args.pipeline = bool(recorded.get('pipeline', False))
    args.actuation = str(recorded.get('actuation', 'ideal'))
    args.baud = int(recorded.get('actuation_baud', 0))
    args.n_segments, args.kn = int(data['n_segments']), float(data['kn'])
    settings = settings_from(args)
    sim = tune.sim_from_record(data['sim_params'], args.n_segments) if 'sim_params' in data \
        else sim_from(args)
    tasks = []
    for i, alpha in enumerate(data['alpha_rad']):
        for j, omega in enumerate(data['omega_rad_s']):
            gait = GaitParams(n_segments=args.n_segments, kn=args.kn, alpha=alpha, omega=omega,
                              head_correction='fixed',
                              correction_gain=float(data['g'][i][j]),
                              correction_phase=float(data['h'][i][j]))
            tasks.append(tune.CellTask((i, j), gait, sim, settings, ('gh',), evaluate_only=True))
    t0 = time.perf_counter()
    args.cells_done = (0, len(tasks))
    results = tune.run_cells(tasks, jobs=args.jobs or os.cpu_count() or 1,
                             progress=_progress(args, t0, ('gh',)))
    shape = (len(data['alpha_rad']), len(data['omega_rad_s']))
    for key, digits in (('peak_deg_s', 3), ('rms_deg_s', 3), ('objective_deg_s', 4)):
        arr = np.zeros(shape)
        for r in results:
            arr[tuple(r['index'])] = r[key]
        if key in data:
            old = np.asarray(data[key], dtype=float)
            change = np.max(np.abs(arr - old) / np.maximum(np.abs(old), 1e-9))
            sys.stdout.write(f'{key}: largest change from the recorded values '
                             f'{100.0 * change:.2f} %\n')
        data[key] = arr.round(digits).tolist()
    data['sim_params'] = tune.sim_record(sim)
    data['gait'] = tune.gait_record(tasks[0].gait_params)
    data['provenance'] = {**data.get('provenance', {}),
                          'evaluate': {**tune.provenance(argv), 'cycles': args.cycles,
                                       'pipeline': args.pipeline}}
    write_table(path, data)
    sys.stdout.write(f'measured {len(tasks)} cells of {path} in '
                     f'{time.perf_counter() - t0:.0f} s\n')
    return 0


class Terminated(KeyboardInterrupt):
    """SIGTERM in the main process: it unwinds like Ctrl-C, so the pool's workers end too."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None):
    """
    Run snake-tune; returns 0, 2 for a bad argument, 1 if a run or the output fails.

    Ctrl-C returns 130 and SIGTERM 143, both within a moment, with no worker left and one
    line saying what was saved.
    """
    if threading.current_thread() is not threading.main_thread():
        return run_main('snake-tune', _main, argv)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return run_main('snake-tune', _main, argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _interrupted(args, out, stop, single):
    """Say what a Ctrl-C or SIGTERM left behind; return the exit status."""
    what, code = ('terminated', 143) if isinstance(stop, Terminated) else ('interrupted', 130)
    done, total = getattr(args, 'cells_done', (0, None))
    if single:
        saved = 'nothing saved (one gait: its result is printed, not written)'
    else:
        state = 'is unchanged' if os.path.exists(out) else 'was not written'
        saved = f'nothing saved: {out} {state}'
        if total:
            saved = f'{done}/{total} cells done, {saved}'
    sys.stderr.write(f'snake-tune: {what}; {saved}\n')
    sys.stderr.flush()
    return code


def _main(argv):
    ap = build_parser()
    args = ap.parse_args(argv)
    argv = sys.argv[1:] if argv is None else list(argv)
    if not 1 <= args.max_runs <= 500:
        ap.error(f'--max-runs {args.max_runs}: must be in [1, 500]')
    if not 2 <= args.harmonic_max_runs <= 500:
        ap.error(f'--harmonic-max-runs {args.harmonic_max_runs}: must be in [2, 500]')
    if not 0 <= args.jobs <= 256:
        ap.error(f'--jobs {args.jobs}: must be in [0, 256] (0 = all cores)')
    if not math.isfinite(args.omega) or args.omega == 0.0:
        ap.error('--omega must be a finite, non-zero rad/s')
    if not math.isfinite(args.gamma_deg) or not 0.5 <= abs(args.gamma_deg) <= 30.0:
        ap.error('--gamma-deg must be in [0.5, 30] in magnitude')
    try:
        gait = gait_for(args)
        settings_from(args)
        sim_from(args)
        tune.episode_options(args.pipeline, args.actuation, args.baud)
    except ValueError as e:
        ap.error(in_degrees(e, _DEGREE_OPTIONS))
    if args.out and not (args.table or args.third or args.turning or args.evaluate):
        make_dirs(os.path.dirname(args.out) or '.')   # before the runs, not after
    out = args.out or os.path.join('config', TABLE_NAME)
    single = not (args.evaluate or args.table or args.third or args.turning)
    try:
        return _run(ap, args, argv, gait, out)
    except KeyboardInterrupt as stop:
        return _interrupted(args, out, stop, single)


def _run(ap, args, argv, gait, out):
    """Run what the command line asks for once it is checked; return the exit status."""
    if args.evaluate:
        try:
            return evaluate_table(args, out, argv)
        except (OSError, ValueError, KeyError) as e:
            ap.error(f'{out}: {e}')
    terms = [t for t, on in (('gh', args.table), ('third', args.third),
                             ('turn', args.turning)) if on]
    if not terms:
        res = tune_one(args, gait, label='')
        kin = serpenoid.kinematic_h(gait.beta_rad)
        sys.stdout.write(
            f'tuned (g, h) = ({res.g:.4f}, {res.h:.4f}) in {res.runs} runs ({res.wall_s:.0f} s); '
            f'peak {res.metrics["peak"]:.2f} deg/s, rms {res.metrics["rms"]:.2f} deg/s; '
            f'kinematic seed (1, {kin:.4f})\n')
        if args.out:
            write_gait_result(args.out, gait, res, argv)
            sys.stdout.write(f'wrote {args.out}\n')
        return 0
    if args.backend != 'pybullet':
        ap.error('--table, --third and --turning tune on the pybullet backend')
    data: dict | None = None      # None: a new table (--table); else the one in out
    if not args.table:
        try:
            data = read_table(out)
            CorrectionTable.load(out)
        except (OSError, ValueError) as e:
            ap.error(f'{out}: {e}')
        assert data is not None          # read, or ap.error exited
        if int(data.get('n_segments', args.n_segments)) != args.n_segments:
            ap.error(f'{out} is for n_segments {data["n_segments"]}: pass --n-segments '
                     f'{data["n_segments"]}')
        args.kn = float(data.get('kn', args.kn))
    try:
        for a in grid_alphas(args) if data is None else data['alpha_rad']:
            gait_for(args, alpha=a)
            if args.turning:
                GaitParams(n_segments=args.n_segments, kn=args.kn, alpha=a,
                           gamma=math.radians(args.gamma_deg))
    except ValueError as e:
        ap.error(in_degrees(e, _DEGREE_OPTIONS))
    make_dirs(os.path.dirname(out) or '.')   # before the runs, not after
    table = run_grid(args, terms, data, argv)
    write_table(out, table)
    sys.stdout.write(f'wrote {out}\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
