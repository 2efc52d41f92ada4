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
Finding the head correction's coupling factors (g, h) for a gait, with an optimiser.

The thesis found (g, h) by hand with a three-stage grid (about 550 simulation runs). Here
Nelder-Mead (scipy) starts from the kinematic prediction, g = 1 and h beta = -beta / 2, and
needs a few dozen runs.

Objective: the L6 norm of the head's yaw rate over whole steady gait cycles,
(mean |r|^6)^(1/6), in deg/s. The peak (L-infinity) is what the thesis reports, but it is
non-smooth and rough (one sample decides it, so rounding the optimum by 4e-4 moved it by 10%
in the measurement model) and Nelder-Mead stalls on it; the RMS (L2) is smooth but lets a
narrow spike through. L6 is smooth and weighs the largest samples most: its optimum is within
a few percent of the peak's, and the tuner reports peak and RMS beside it.

Backends (evaluate(g, h) -> metrics):
    kinematic    the ideal body that follows its own path (analytic; the answer is exact)
    quasistatic  snake_sim.tuning.quasistatic, viscous wheel slip, no dynamics (fast)
    pybullet     snake_sim.evaluation.episode.run_episode, the full simulation

Tables (snake-tune --table): tune_cell tunes one (alpha, omega) cell, (g, h) and then its
harmonic terms, seeded on its own; run_cells runs the cells in a 'spawn' process pool, so a
table for one robot takes minutes and does not depend on the number of processes.
"""

import dataclasses
import math
import signal
import threading
import time

import numpy as np
from scipy.optimize import minimize

from snake_gait import serpenoid
from snake_gait.params import GaitParams

OBJECTIVE_P = 6
_SIGNAL_POLL_S = 0.1   # a Ctrl-C or SIGTERM is acted on within this, s (run_cells)


def objective_from_rates(rates_deg_s):
    """Return the L6 norm (deg/s) of a head yaw-rate trace: the tuner's objective."""
    r = np.abs(np.asarray(rates_deg_s, dtype=float))
    return float(np.mean(r ** OBJECTIVE_P) ** (1.0 / OBJECTIVE_P))


@dataclasses.dataclass
class TuneResult:
    """The tuned (g, h), normalised (g >= 0, h in [0, 2 pi / beta)), and how it was found."""

    g: float
    h: float
    runs: int
    objective: float
    metrics: dict
    seed: tuple
    history: list

    def as_dict(self):
        """Return a JSON/YAML-friendly summary (no traces)."""
        return {'g': self.g, 'h': self.h, 'runs': self.runs, 'objective_deg_s': self.objective,
                'peak_deg_s': self.metrics.get('peak'), 'rms_deg_s': self.metrics.get('rms'),
                'seed': list(self.seed)}


def tune_gh(evaluate, beta, seed=None, max_runs=60, step=(0.08, 0.35), xatol=2e-3,
            fatol=0.02, progress=None, normalise=None):
    """
    Minimise the objective over (g, h) with Nelder-Mead from seed (default: kinematic).

    evaluate(g, h) returns a dict with 'objective', 'peak' and 'rms' (deg/s). Runs are
    counted and cached, so a point is never simulated twice; at most max_runs are made.
    progress(run, g, h, metrics) is called after each run. normalise(x, y, beta) maps a
    point to its one spelling (default serpenoid.normalise_gh). Returns a TuneResult.
    """
    if seed is None:
        seed = (1.0, serpenoid.kinematic_h(beta))
    cache: dict = {}
    history = []

    normalise = normalise or serpenoid.normalise_gh

    def norm(x):
        g, h = normalise(float(x[0]), float(x[1]), beta)
        return round(g, 9), round(h, 9)

    def fun(x):
        key = norm(x)
        if key not in cache:
            if len(cache) >= max_runs:
                return min(m['objective'] for m in cache.values()) + 1e6
            m = evaluate(*key)
            cache[key] = m
            history.append((key[0], key[1], m['objective'], m['peak'], m['rms']))
            if progress is not None:
                progress(len(cache), key[0], key[1], m)
        return cache[key]['objective']

    x0 = np.array(seed, dtype=float)
    simplex = np.array([x0, x0 + [step[0], 0.0], x0 + [0.0, step[1]]])
    minimize(fun, x0, method='Nelder-Mead',
             options={'initial_simplex': simplex, 'maxfev': max_runs + 20, 'xatol': xatol,
                      'fatol': fatol})
    best = min(cache, key=lambda k: cache[k]['objective'])
    m = cache[best]
    return TuneResult(best[0], best[1], len(cache), m['objective'],
                      {k: v for k, v in m.items() if not isinstance(v, np.ndarray)},
                      tuple(seed), history)


def kinematic_evaluator(gait_params, samples=720):
    """
    Return evaluate(g, h) for the ideal body that follows its own path (analytic oracle).

    The head's residual yaw is a cos(phase + beta / 2) - g a cos(h beta - phase); its rate is
    omega times the derivative in phase. The minimum is exactly (1, kinematic_h(beta)).
    """
    beta = gait_params.beta_rad
    a = gait_params.winding_angle
    omega = abs(gait_params.omega)
    ph = np.linspace(0.0, 2.0 * math.pi, samples, endpoint=False)

    def evaluate(g, h):
        rate = omega * (-a * np.sin(ph + beta / 2.0) - g * a * np.sin(h * beta - ph))
        r = np.degrees(rate)
        return {'objective': objective_from_rates(r), 'peak': float(np.max(np.abs(r))),
                'rms': float(np.sqrt(np.mean(r * r)))}

    return evaluate


def quasistatic_evaluator(gait_params, model=None, duration_s=None):
    """Return evaluate(g, h) on the quasi-static model (snake_sim.tuning.quasistatic)."""
    from snake_sim.tuning.quasistatic import run_quasistatic
    period = 2.0 * math.pi / abs(gait_params.omega)
    duration = duration_s or (3.0 * period + 4.0)

    def evaluate(g, h):
        p = dataclasses.replace(gait_params, head_correction='fixed', correction_gain=g,
                                correction_phase=h)
        m = run_quasistatic(p, duration, model=model)
        r = np.degrees(m['steady_head_yaw_rate'])
        return {'objective': objective_from_rates(r), **m['head_yaw_rate_deg_s'],
                'speed_m_s': m['speed_m_s']}

    return evaluate


def check_actuation(pipeline, actuation):
    """Raise ValueError unless actuation is a command path, and a board has the pipeline."""
    from snake_common.validation import one_of
    from snake_sim.physics.params import ACTUATIONS
    one_of('actuation', actuation, ACTUATIONS)
    if actuation != 'ideal' and not pipeline:
        raise ValueError(f'actuation = {actuation!r} needs pipeline = true (the board is on '
                         "the pipeline's command path)")


def episode_options(pipeline, actuation='ideal', actuation_baud=0):
    """
    Return run_episode's keyword arguments for the path to tune through.

    pipeline: the in-process equivalent of the ROS pipeline (run_episode(pipeline=True): gait
    commands at 50 Hz that the servos follow, the modelled head IMU); raises ValueError when
    this version's run_episode has no such path. actuation, actuation_baud: the command path
    within it (sim_node's parameters): 'ideal', or a servo board through the driver's own
    chain and link (its frames, line time, the board's interpolation), so that a table is
    tuned for the robot's path, not the simulation's ideal one. A board needs the pipeline.
    """
    check_actuation(pipeline, actuation)
    if not pipeline:
        return {}
    import inspect
    from snake_sim.evaluation.episode import run_episode
    if 'pipeline' not in inspect.signature(run_episode).parameters:
        raise ValueError('pipeline: this version of snake_sim.evaluation.episode.run_episode '
                         'has no in-process pipeline path')
    if actuation == 'ideal':
        return {'pipeline': True}
    return {'pipeline': True, 'actuation': actuation, 'actuation_baud': int(actuation_baud)}


def pybullet_evaluator(gait_params, sim_params=None, cycles=4.0, pipeline=False,
                       actuation='ideal', actuation_baud=0):
    """
    Return evaluate(g, h) on the PyBullet simulation (snake_sim.evaluation.episode.run_episode).

    pipeline, actuation, actuation_baud: the path each episode runs through
    (episode_options).
    """
    from snake_sim.evaluation.episode import run_episode, settle_time
    from snake_sim.evaluation.metrics import lowpass
    period = 2.0 * math.pi / abs(gait_params.omega)
    options = episode_options(pipeline, actuation, actuation_baud)

    def evaluate(g, h):
        p = dataclasses.replace(gait_params, head_correction='fixed', correction_gain=g,
                                correction_phase=h)
        res = run_episode(p, sim_params, duration_s=settle_time(p) + cycles * period,
                          **options)
        t = res.series['t']
        win = res.metrics['window']
        sel = (t >= win['start_s']) & (t <= win['end_s'])
        rate_hz = res.sim_params.physics_rate_hz
        r = np.degrees(lowpass(res.series['head_yaw_rate'], rate_hz)[sel])
        return {'objective': objective_from_rates(r),
                'peak': res.metrics['head_yaw_rate_deg_s']['peak'],
                'rms': res.metrics['head_yaw_rate_deg_s']['rms'],
                'speed_m_s': res.metrics['speed_m_s']}

    return evaluate


def _steady(res):
    t = res.series['t']
    win = res.metrics['window']
    return (t >= win['start_s']) & (t <= win['end_s'])


HARMONICS = {2: 'turn', 3: 'third'}    # order -> the GaitParams / table prefix


def harmonic_scale(order, gait_params):
    """Return what the harmonic term of order scales with: gamma (2) or the winding angle (3)."""
    return gait_params.gamma if order == 2 else gait_params.winding_angle


def pybullet_harmonic_evaluator(order, gait_params, sim_params=None, cycles=4.0,
                                pipeline=False, actuation='ideal', actuation_baud=0):
    """
    Return evaluate(k, h) of the harmonic term of order (2: turning, 3: third) in PyBullet.

    gait_params carries the (g, h) to keep (head_correction 'fixed'), the other harmonic
    term, and the gamma to tune at. The objective is the L6 norm of the head's yaw rate about
    its mean (the turn; zero when going straight).
    """
    from snake_sim.evaluation.episode import run_episode, settle_time
    from snake_sim.evaluation.metrics import lowpass
    period = 2.0 * math.pi / abs(gait_params.omega)
    prefix = HARMONICS[order]
    options = episode_options(pipeline, actuation, actuation_baud)

    def evaluate(k, h):
        p = dataclasses.replace(gait_params, head_correction='fixed',
                                **{f'{prefix}_k': k, f'{prefix}_h': h})
        res = run_episode(p, sim_params, duration_s=settle_time(p) + cycles * period,
                          **options)
        sel = _steady(res)
        rate_hz = res.sim_params.physics_rate_hz
        r = np.degrees(lowpass(res.series['head_yaw_rate'], rate_hz)[sel])
        r = r - np.mean(r)
        return {'objective': objective_from_rates(r), 'peak': float(np.max(np.abs(r))),
                'rms': float(np.sqrt(np.mean(r * r))), 'series': res.series, 'sel': sel}

    return evaluate


def harmonic_seed(order, metrics, gait_params):
    """
    Return a (k, h) seed for the harmonic term of order from one run without it.

    The head's yaw, detrended (the turn), has a harmonic |c| cos(order phase + arg c); the
    term -k scale cos(order (h beta - phase)) cancels it for k = |c| / |scale| and
    order h beta = -arg c (half a period on when scale < 0).
    """
    s, sel = metrics['series'], metrics['sel']
    ph = s['phase'][sel]
    yaw = np.unwrap(s['head_yaw'][sel])
    yaw = yaw - np.polyval(np.polyfit(ph, yaw, 1), ph)
    c = 2.0 * np.mean(yaw * np.exp(-1j * order * ph))
    beta = gait_params.beta_rad
    scale = harmonic_scale(order, gait_params)
    period = 2.0 * math.pi / (order * beta)
    k = abs(c) / abs(scale)
    h = (-np.angle(c) / (order * beta)) % period
    if scale < 0:
        h = (h + period / 2.0) % period
    return float(k), float(h)


def tune_harmonic(order, gait_params, sim_params=None, max_runs=40, cycles=4.0,
                  progress=None, pipeline=False, actuation='ideal', actuation_baud=0):
    """
    Tune the harmonic term of order (2: turning, 3: third) for gait_params; a TuneResult.

    Seeded from one run without the term; if the term does not help, it is left out (k = 0).
    """
    evaluate = pybullet_harmonic_evaluator(order, gait_params, sim_params, cycles, pipeline,
                                           actuation, actuation_baud)
    first = evaluate(0.0, 0.0)
    seed = harmonic_seed(order, first, gait_params)

    def lean(k, h):
        m = evaluate(k, h)
        return {key: v for key, v in m.items() if key not in ('series', 'sel')}

    res = tune_gh(lean, gait_params.beta_rad, seed=seed, max_runs=max_runs - 1,
                  step=(0.3 * max(seed[0], 0.05), 0.25 * 2.0 / order), progress=progress,
                  normalise=lambda k, h, beta: serpenoid.normalise_harmonic(order, k, h, beta))
    res.runs += 1
    res.baseline = {key: v for key, v in first.items() if key not in ('series', 'sel')}
    if res.objective >= res.baseline['objective']:
        # The term did not help on this gait: leave it out rather than keep a worse one.
        res.g, res.h, res.objective = 0.0, seed[1], res.baseline['objective']
        res.metrics = dict(res.baseline)
    return res


def unwrap_grid(values, period):
    """
    Return a copy of the 2-D grid values (rows alpha, columns omega) on one branch.

    A phase factor such as h is periodic; the tuner may return neighbouring cells a period
    apart, and interpolating between them would be meaningless. Walk the grid row by row and
    shift each cell by whole periods to be nearest its left (or upper) neighbour.
    """
    out = np.array(values, dtype=float)
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            if j > 0:
                ref = out[i, j - 1]
            elif i > 0:
                ref = out[i - 1, j]
            else:
                continue
            out[i, j] += period * round((ref - out[i, j]) / period)
    return out


def thesis_gait(omega, **kwargs):
    """Return the thesis gait (a = pi / 3, Kn = 1, n = 9) at omega rad/s."""
    return GaitParams.from_winding(a=math.pi / 3, kn=1.0, n_segments=9, omega=omega, **kwargs)


# --- Tables: every cell of an (alpha, omega) grid, cells in parallel -----------------------

@dataclasses.dataclass(frozen=True)
class TunerSettings:
    """
    How snake-tune tunes each cell of a table (recorded in the table file).

    max_runs: PyBullet runs for (g, h) per cell; harmonic_max_runs: for each harmonic term
    (third, turning), its seed run included; cycles: steady gait cycles per run; xatol,
    fatol: Nelder-Mead's stopping tolerances (h units, deg/s); step: the initial simplex
    (g, h) around the kinematic seed; turn_gamma_rad: the gamma the turning term is tuned at;
    pipeline: run every episode through the in-process equivalent of the ROS pipeline (50 Hz
    commands, the servos following them, the sensor model of sim_params) instead of the
    gait stepped at the physics rate; actuation, actuation_baud: its command path ('ideal',
    or a servo board through the driver's chain and link at that baud rate, 0: the board's
    default; episode_options), for a table tuned for the robot's path.
    """

    max_runs: int = 24
    harmonic_max_runs: int = 12
    cycles: float = 3.0
    xatol: float = 5e-3
    fatol: float = 0.05
    step: tuple = (0.06, 0.2)
    turn_gamma_rad: float = math.radians(10.0)
    pipeline: bool = False
    actuation: str = 'ideal'
    actuation_baud: int = 0

    def __post_init__(self):
        from snake_common.validation import in_range
        for name in ('max_runs', 'harmonic_max_runs'):
            v = getattr(self, name)
            if not isinstance(v, int) or not 1 <= v <= 500:
                raise ValueError(f'{name} = {v!r} is not allowed: it must be an integer in '
                                 '[1, 500]')
        in_range('cycles', self.cycles, 2.0, 100.0, unit='gait cycles')
        in_range('xatol', self.xatol, 0.0, 1.0, low_open=True)
        in_range('fatol', self.fatol, 0.0, 100.0, low_open=True, unit='deg/s')
        in_range('turn_gamma_rad', abs(self.turn_gamma_rad), 0.005, 0.6, unit='rad')
        if not isinstance(self.pipeline, bool):
            raise ValueError(f'pipeline = {self.pipeline!r} is not allowed: it must be true or '
                             'false')
        if not isinstance(self.actuation_baud, int) or not 0 <= self.actuation_baud <= 10**7:
            raise ValueError(f'actuation_baud = {self.actuation_baud!r} is not allowed: it must '
                             "be an integer in [0, 10000000] bit/s (0: the board's default)")
        check_actuation(self.pipeline, self.actuation)

    def as_dict(self):
        """Return the settings as plain YAML types."""
        d = dataclasses.asdict(self)
        d['step'] = [float(s) for s in self.step]
        return d


@dataclasses.dataclass(frozen=True)
class CellTask:
    """
    One cell of a table to tune: its gait, simulation, settings and which terms.

    terms: any of 'gh', 'third', 'turn', in that order within the cell. Without 'gh', the
    cell's (g, h) (and the other harmonic term) come from gait_params (head_correction
    'fixed'). Every cell is seeded on its own (the kinematic (g, h), the harmonic terms from
    one run without them), so cells do not depend on each other and run in any order.
    """

    index: tuple
    gait_params: GaitParams
    sim_params: object
    settings: TunerSettings
    terms: tuple = ('gh', 'third', 'turn')
    evaluate_only: bool = False


def tune_cell(task):
    """
    Tune (or, with evaluate_only, measure) one cell; return a dict of plain numbers.

    Keys: index, runs, wall_s, cpu_s (this process's CPU time), and per term: g, h,
    peak_deg_s, rms_deg_s, objective_deg_s ('gh'); {third,turn}_k, _h, _runs,
    _peak_before_deg_s, _peak_after_deg_s. Module-level so a process pool can pickle it;
    each call builds its own PyBullet DIRECT clients.
    """
    import time
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    s = task.settings
    gait = dataclasses.replace(task.gait_params, head_correction='fixed')
    out: dict = {'index': list(task.index), 'runs': 0}
    if 'gh' in task.terms:
        evaluate = pybullet_evaluator(dataclasses.replace(gait, gamma=0.0), task.sim_params,
                                      cycles=s.cycles, pipeline=s.pipeline,
                                      actuation=s.actuation, actuation_baud=s.actuation_baud)
        if task.evaluate_only:
            gh = (gait.correction_gain, gait.correction_phase)
            m = evaluate(*gh)
            res = TuneResult(*gh, 1, m['objective'], m, gh, [])
        else:
            res = tune_gh(evaluate, gait.beta_rad, max_runs=s.max_runs, step=s.step,
                          xatol=s.xatol, fatol=s.fatol, progress=_count_run)
        gait = dataclasses.replace(gait, correction_gain=res.g, correction_phase=res.h)
        out.update({'g': res.g, 'h': res.h, 'gh_runs': res.runs,
                    'peak_deg_s': res.metrics['peak'], 'rms_deg_s': res.metrics['rms'],
                    'objective_deg_s': res.objective})
        out['runs'] += res.runs
    for order, prefix in sorted(HARMONICS.items(), reverse=True):     # third, then turn
        if prefix not in task.terms or task.evaluate_only:
            continue
        gamma = s.turn_gamma_rad if order == 2 else 0.0
        hg = dataclasses.replace(gait, gamma=gamma)
        _count_run()        # the seed run, made before the optimiser's
        res = tune_harmonic(order, hg, task.sim_params, max_runs=s.harmonic_max_runs,
                            cycles=s.cycles, pipeline=s.pipeline, progress=_count_run,
                            actuation=s.actuation, actuation_baud=s.actuation_baud)
        gait = dataclasses.replace(gait, **{f'{prefix}_k': res.g, f'{prefix}_h': res.h})
        out.update({f'{prefix}_k': res.g, f'{prefix}_h': res.h, f'{prefix}_runs': res.runs,
                    f'{prefix}_peak_before_deg_s': res.baseline['peak'],
                    f'{prefix}_peak_after_deg_s': res.metrics['peak']})
        out['runs'] += res.runs
    out['wall_s'] = time.perf_counter() - t0
    out['cpu_s'] = time.process_time() - cpu0
    return out


# The runs made so far by the cells of this process or pool (shared memory; display only).
_RUNS = None


def _count_run(*_args):
    if _RUNS is not None:
        with _RUNS.get_lock():
            _RUNS.value += 1


def _init_worker(counter):
    global _RUNS
    _RUNS = counter


def _init_pool_worker(counter):
    """Set up a pool worker: Ctrl-C is the main process's to handle (it ends the pool)."""
    # Spawned with SIGINT blocked (_Signals.starting): ignored from here on, and a Ctrl-C
    # that came while this worker started, pending until now, is dropped with it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, 'pthread_sigmask'):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    _init_worker(counter)


def _terminate_workers(pool):
    """End a ProcessPoolExecutor's workers now (running cells are dropped, not waited for)."""
    stop = getattr(pool, 'terminate_workers', None)     # Python 3.14+
    if stop is not None:
        stop()
        return
    for proc in list((getattr(pool, '_processes', None) or {}).values()):
        if proc.is_alive():
            proc.terminate()
    for proc in list((getattr(pool, '_processes', None) or {}).values()):
        proc.join(timeout=1.0)
        if proc.is_alive():
            proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)


class _Signals:
    """
    SIGINT and SIGTERM taken at safe points while the pool runs (main thread only).

    A KeyboardInterrupt raised at any bytecode could land inside concurrent.futures' own
    locking (a future's condition, the pool's shutdown lock) and leave a lock held that
    the pool's shutdown then waits for: snake-tune hung after a Ctrl-C. Here a signal is
    only noted, and check() calls the handler that was installed before (Ctrl-C's
    KeyboardInterrupt, snake-tune's SIGTERM) between two waits. While the workers start
    (spawned: Python from the start, SIG_IGN only in their initializer) SIGINT is blocked
    in the thread that spawns them, and the signal mask is kept across fork and exec: no
    worker dies half-started, each drops a pending one when its initializer ignores SIGINT,
    and the main process notes its Ctrl-C at once or when it unblocks it (running()). It
    was ignored here before, and a Ctrl-C in that window was lost: snake-tune ran on (the
    clean-clone suite's Ctrl-C tests, twice).
    """

    NUMS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.main = threading.current_thread() is threading.main_thread()
        self.caught = []
        self.previous = {}
        self.blocked = False      # SIGINT blocked by starting(), until running()

    def _note(self, signum, frame):
        self.caught.append(signum)

    def starting(self):
        """Note both, SIGINT blocked in this thread: the pool is about to spawn its workers."""
        if self.main:
            # getsignal is None for a handler not set from Python: left alone then.
            self.previous = {n: h for n in self.NUMS
                             if (h := signal.getsignal(n)) is not None}
            for n in self.previous:
                if self.previous[n] is not signal.SIG_IGN:   # ignored stays ignored
                    signal.signal(n, self._note)
            # The workers are spawned from this thread and inherit its mask (a handler they
            # do not: exec resets it); one delivered to another thread is noted meanwhile.
            if hasattr(signal, 'pthread_sigmask'):
                self.blocked = signal.SIGINT not in signal.pthread_sigmask(
                    signal.SIG_BLOCK, {signal.SIGINT})
            elif signal.SIGINT in self.previous:   # no signal masks (Windows): as before
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    def running(self):
        """Unblock SIGINT (a pending one is noted now): the workers ignore it themselves."""
        if self.main:
            if signal.getsignal(signal.SIGINT) is signal.SIG_IGN and \
                    self.previous.get(signal.SIGINT) not in (None, signal.SIG_IGN):
                signal.signal(signal.SIGINT, self._note)    # the fallback without masks
            self._unblock()

    def _unblock(self):
        if self.blocked:
            self.blocked = False
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})   # a pending one: now

    def restore(self):
        """Put the previous handlers back (and SIGINT unblocked, if this blocked it)."""
        if not self.main:
            return
        if self.blocked and self.previous.get(signal.SIGINT) not in (None, signal.SIG_IGN):
            signal.signal(signal.SIGINT, self._note)   # a pending Ctrl-C: noted, not raised
        self._unblock()                                # inside the pool's clean-up
        for n, h in self.previous.items():
            signal.signal(n, h)

    def check(self):
        """Act on a noted signal now, as the previous handler would (it raises)."""
        if not self.caught:
            return
        signum = self.caught[0]
        self.restore()
        handler = self.previous.get(signum)
        if callable(handler):
            handler(signum, None)
        raise KeyboardInterrupt()


def run_cells(tasks, jobs=1, progress=None, heartbeat=None, heartbeat_s=15.0):
    """
    Run tune_cell on every task, jobs at a time; return the results in the tasks' order.

    jobs > 1 uses a process pool with the 'spawn' start method: a PyBullet client must not
    be shared across a fork, and every worker makes its own. Each cell is independent and
    the simulation deterministic, so the results do not depend on jobs. progress(done,
    total, result) is called as each cell finishes; heartbeat(done, total, runs) every
    heartbeat_s seconds between (runs: simulation runs made so far by all cells).

    The workers ignore SIGINT: a Ctrl-C (which the terminal sends to every process of the
    group) reaches the main process only, and any exception there (KeyboardInterrupt, or
    what a SIGTERM handler raises) terminates the workers before it propagates, so no
    worker outlives the command and no queued cell is run after it.
    """
    import multiprocessing
    tasks = list(tasks)
    results = [None] * len(tasks)
    ctx = multiprocessing.get_context('spawn')
    counter = ctx.Value('q', 0)
    if jobs <= 1 or len(tasks) <= 1:
        _init_worker(counter)
        for k, task in enumerate(tasks):
            results[k] = tune_cell(task)
            if progress is not None:
                progress(k + 1, len(tasks), results[k])
        return results
    import concurrent.futures
    # The slowest cells (low omega: long cycles) first, so the pool ends evenly.
    order = sorted(range(len(tasks)), key=lambda k: abs(tasks[k].gait_params.omega))
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=min(jobs, len(tasks)),
                                                  mp_context=ctx, initializer=_init_pool_worker,
                                                  initargs=(counter,))
    signals = _Signals()
    try:
        signals.starting()
        futures = {pool.submit(tune_cell, tasks[k]): k for k in order}
        signals.running()
        signals.check()
        pending = set(futures)
        done = 0
        beat = time.monotonic() + heartbeat_s
        while pending:
            finished, pending = concurrent.futures.wait(
                pending, timeout=_SIGNAL_POLL_S, return_when=concurrent.futures.FIRST_COMPLETED)
            signals.check()
            for fut in finished:
                k = futures[fut]
                results[k] = fut.result()
                done += 1
                beat = time.monotonic() + heartbeat_s
                if progress is not None:
                    progress(done, len(tasks), results[k])
            if time.monotonic() >= beat:
                beat = time.monotonic() + heartbeat_s
                if heartbeat is not None:
                    heartbeat(done, len(tasks), counter.value)
    except BaseException:
        signals.restore()
        _terminate_workers(pool)
        raise
    signals.restore()
    pool.shutdown(wait=True)
    return results


def provenance(argv=None):
    """Return what regenerating a table needs beyond its settings: versions, revision, date."""
    import datetime
    import importlib.metadata
    import platform
    import sys
    versions: dict = {'python': platform.python_version()}
    for pkg in ('numpy', 'scipy', 'pybullet', 'snake_robot'):
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = None
    from snake_common.resources import source_revision
    rev = source_revision()
    argv = sys.argv[1:] if argv is None else argv
    return {'command': ' '.join(['snake-tune'] + [str(a) for a in argv]),
            'date': datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds'),
            'git_revision': rev, 'versions': versions}


def gait_record(gait_params):
    """Return the gait fields a table depends on (the ramps set the settle time)."""
    p = gait_params
    return {'n_segments': p.n_segments, 'kn': float(p.kn), 'beta_rad': float(p.beta_rad),
            'alpha_rate_rad_s': float(p.alpha_rate_rad_s),
            'omega_accel_rad_s2': float(p.omega_accel_rad_s2),
            'gamma_rate_rad_s': float(p.gamma_rate_rad_s),
            'servo_max_speed_rad_s': float(p.servo_max_speed_rad_s),
            'joint_limit_rad': float(p.joint_limit_rad)}


def sim_from_record(record, n_segments):
    """Return the SimParams a table records (fields this version does not know are ignored)."""
    from snake_sim.physics.params import SimParams
    known = {f.name for f in dataclasses.fields(SimParams)}
    kw: dict = {k: (tuple(v) if isinstance(v, list) else v) for k, v in dict(record).items()
                if k in known}
    kw['n_segments'] = n_segments
    return SimParams(**kw)


def sim_record(sim_params):
    """Return SimParams as plain YAML types."""
    d = dataclasses.asdict(sim_params)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
