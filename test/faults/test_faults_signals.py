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
Workers that outlive Ctrl-C (issue 20): snake-tune ends its pool on SIGINT and SIGTERM.

snake-tune runs as the console script does (python -m, its own process group, as a shell
starts it). The signal is sent once its workers run: each worker has set SIGINT to ignored
(its pool initializer has run), which /proc/<pid>/status shows. Ctrl-C reaches the whole
process group, as a terminal sends it; SIGTERM only the main process, as `kill` does.
"""

import os
import signal
import subprocess
import sys
import time

from node_process import node_env
import pytest

pytest.importorskip('pybullet')

SIGINT_BIT = 1 << (signal.SIGINT - 1)


def _procs():
    """Return {pid: (ppid, pgrp, SigIgn mask)} of the processes alive now (not zombies)."""
    out = {}
    for name in os.listdir('/proc'):
        if not name.isdigit():
            continue
        try:
            with open(f'/proc/{name}/stat') as f:
                stat = f.read()
            with open(f'/proc/{name}/status') as f:
                status = f.read()
        except OSError:
            continue
        fields = stat[stat.rindex(')') + 2:].split()
        if fields[0] in ('Z', 'X'):
            continue
        ignored = next(int(ln.split()[1], 16) for ln in status.splitlines()
                       if ln.startswith('SigIgn:'))
        out[int(name)] = (int(fields[1]), int(fields[2]), ignored)
    return out


def _cmdline(pid):
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as f:
            return f.read().decode(errors='replace')
    except OSError:
        return ''


def _workers(pid, set_up=True):
    """
    Return the pids of pid's pool workers past their initializer (they ignore SIGINT).

    set_up=False: every worker that exists, set up or not (spawned with SIGINT blocked).
    """
    return sorted(p for p, (ppid, _, ignored) in _procs().items()
                  if ppid == pid and (ignored & SIGINT_BIT or not set_up) and
                  'spawn_main' in _cmdline(p))


def _group(pgrp):
    return sorted(p for p, (_, group, _) in _procs().items() if group == pgrp)


def _left(pgrp, grace_s=5.0):
    """
    Return the processes of group pgrp left once its leader (snake-tune) has exited.

    A pool worker left is a defect at once (snake-tune joins its workers before it exits).
    multiprocessing's resource tracker (started with the pool's locks, a process of the
    group) exits by itself when the leader's end closes its pipe, a moment later: a
    clean-clone run found one process of the group still there as communicate() returned.
    Anything but a worker gets grace_s to go; the rest is returned as (pid, command line).
    """
    group = _group(pgrp)
    workers = [p for p in group if 'spawn_main' in _cmdline(p)]
    if workers:
        return [(p, _cmdline(p)) for p in workers]
    deadline = time.monotonic() + grace_s
    while group and time.monotonic() < deadline:
        time.sleep(0.02)
        group = _group(pgrp)
    return [(p, _cmdline(p)) for p in group]


def _start_tune(out):
    """Start a 4-cell, 2-worker snake-tune writing out, in a session (group) of its own."""
    return subprocess.Popen(
        [sys.executable, '-m', 'snake_sim.cli.tune', '--table', '--windings-deg', '30,45',
         '--omegas', '1.5,3', '--jobs', '2', '--out', str(out), '--quiet'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=node_env(),
        start_new_session=True)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_snake_tune_stops_within_2_s_with_no_worker_left_and_says_what_was_saved(
        signum, tmp_path):
    out = tmp_path / 'table.yaml'
    proc = _start_tune(out)
    try:
        deadline = time.monotonic() + 120.0
        workers = []
        while len(workers) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
            workers = _workers(proc.pid)
        assert len(workers) == 2, proc.communicate(timeout=10)
        time.sleep(0.5)     # the workers are in their first cell
        assert proc.poll() is None
        sent = time.monotonic()
        if signum == signal.SIGINT:
            os.killpg(proc.pid, signal.SIGINT)      # Ctrl-C: the terminal's whole group
        else:
            os.kill(proc.pid, signal.SIGTERM)       # kill <pid>: the main process only
        stdout, stderr = proc.communicate(timeout=30)
        took = time.monotonic() - sent
        left = [p for p in workers if p in _procs()]
        group = _left(proc.pid)
    finally:
        for pid in _group(proc.pid):
            os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.wait()
    assert took < 2.0, (took, stderr)
    assert left == [] and group == [], (left, group)
    assert proc.returncode == (130 if signum == signal.SIGINT else 143), stderr
    said = [ln for ln in stderr.splitlines() if ln.strip()]
    what = 'interrupted' if signum == signal.SIGINT else 'terminated'
    assert said == [f'snake-tune: {what}; 0/4 cells done, nothing saved: {out} was not '
                    'written'], stderr
    assert not out.exists() and not (tmp_path / 'table.yaml.part').exists()


def test_snake_tune_ctrl_c_while_its_workers_start_ends_it(tmp_path):
    # Ctrl-C as soon as the workers exist, before they have set up (a spawned worker runs
    # Python from the start): no worker may die of it half-started and hang the pool.
    out = tmp_path / 'table.yaml'
    proc = _start_tune(out)
    try:
        deadline = time.monotonic() + 120.0
        while len(_workers(proc.pid, set_up=False)) < 2 and proc.poll() is None and \
                time.monotonic() < deadline:
            time.sleep(0.005)
        assert proc.poll() is None
        os.killpg(proc.pid, signal.SIGINT)
        _stdout, stderr = proc.communicate(timeout=30)
        group = _left(proc.pid)
    finally:
        for pid in _group(proc.pid):
            os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.wait()
    assert proc.returncode == 130 and group == [], stderr
    assert 'Traceback' not in stderr and not out.exists(), stderr


def test_a_ctrl_c_while_the_pool_spawns_its_workers_is_acted_on_not_lost():
    # Between starting() and running() the main process spawns the workers; a Ctrl-C then
    # (the terminal's, to the whole group) used to be ignored, and snake-tune ran on. It is
    # blocked there, so it arrives once the workers are spawned and ends the run.
    from snake_sim.tuning.tune import _Signals
    signals = _Signals()
    try:
        signals.starting()
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)      # noted (another thread took it) or pending (this one blocks it)
        signals.running()
        with pytest.raises(KeyboardInterrupt):
            signals.check()
    finally:
        signals.restore()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, set())
