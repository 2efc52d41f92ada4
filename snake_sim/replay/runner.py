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
Replay a rosbag2 of joy, gait/command or joint_commands into the gait and the simulation.

No ROS: the bag is read with rosbags (MCAP or sqlite3; a bag folder or a single .mcap /
.db3 file), the chosen topic's messages become plain tuples with their receive (log) times,
and a driver object feeds them, at those times mapped onto simulation time, into the nodes'
own loops, as the nodes would get them:

- joy -> snake_gait.teleop.Teleop (deadman, turbo, alpha steps, mode buttons, joy watchdog)
  -> gait_node's loop (snake_gait.loop.GaitLoop: its command watchdog) -> sim_node's loop;
- gait/command -> snake_gait.commands.parse_gait_command -> gait_node's loop -> sim_node's
  loop;
- joint_commands -> sim_node's loop (snake_sim.physics.loop.SimLoop) directly.

With a gait, the run is the in-process pipeline (run_episode(pipeline=True)): gait_node's
loop ticks at command_rate_hz (50 Hz) on sim-owned time, handed before each tick what
arrived by then, and its joint_commands reach sim_node's loop in lockstep. Without
(joint_commands), sim_node's loop runs alone in sim-owned time (publish_clock, no
lockstep) and each message reaches SimLoop.command when the simulation reaches its receive
time, stamped with that time, as gait_node in sim-owned time stamps what it sends: so
sim_node's rules apply (a bad message rejected whole; between messages the targets follow
the message's velocity for up to command_extrapolation_s, then hold; after
command_timeout_s without a message the pose is held).

    rec = read_bag('snake_run')                 # detects the topic, raises BagError
    res = run_replay(rec, GaitParams(), SimParams())
    res.episode.metrics['speed_m_s'], res.stats.as_dict()

The bag's header stamps are never used: like the nodes' watchdogs, the replay goes by
arrival time (a joint_commands message reaches sim_node's loop stamped with it).
"""

import collections
import dataclasses
import math
import os
import pathlib
import re
import typing

import numpy as np

from snake_common.validation import in_range
from snake_gait.commands import JointCommandRejected
from snake_gait.commands import parse_gait_command
from snake_gait.commands import parse_joint_targets
from snake_gait.commands import ParsedCommand
from snake_gait.loop import GaitLoop
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.teleop import next_in_cycle
from snake_gait.teleop import Teleop
from snake_gait.teleop import TeleopParams

KINDS = ('joy', 'gait_command', 'joint_commands')
PRIORITY = ('joint_commands', 'gait_command', 'joy')     # when a bag has several
KIND_TOPICS = {'joy': 'joy', 'gait_command': 'gait/command',
               'joint_commands': 'joint_commands'}
JOY_TYPE = 'sensor_msgs/msg/Joy'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
JOY_CONFIGS = ('game_controller', 'xbox', 'ps4')         # config/teleop/<name>.yaml
DEFAULT_TAIL_S = 3.0
DEFAULT_COMMAND_TIMEOUT_S = GaitNodeSettings.command_timeout_s   # gait_node's default
DEFAULT_EXTRAPOLATION_S = 0.05       # sim_node's command_extrapolation_s
PIPELINE_RATE_HZ = GaitNodeSettings.rate_hz     # gait_node's default rate_hz
_EPS_S = 1e-9
_JOINT_NAME = re.compile(r'^joint_(\d+)_(yaw|pitch)$')

JoyMessage = collections.namedtuple('JoyMessage', 'axes buttons')
JointMessage = collections.namedtuple('JointMessage', 'names positions velocities')


class BagError(Exception):
    """A bag that cannot be replayed; the message is one line meant for the user."""


class UnreadableBag(BagError):
    """A bag file that is there but damaged: rosbags cannot read it (a run-time failure)."""


# -- reading ----------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Recording:
    """
    The input messages of one topic of a bag, ready to replay.

    times_s: receive (log) time of each message relative to the first one, s. messages:
    JoyMessage or JointMessage tuples. topics: every topic of the bag -> its type.
    other_inputs: (topic, kind) of the replayable topics that were not chosen.
    undecodable: messages of the topic that could not be deserialized (left out).
    """

    path: str
    storage: str
    topic: str
    msgtype: str
    kind: str
    times_s: tuple
    messages: tuple
    topics: dict
    other_inputs: tuple = ()
    undecodable: int = 0

    @property
    def duration_s(self):
        """Return the time from the first to the last message, s."""
        return self.times_s[-1] if self.times_s else 0.0


def kind_of(topic, msgtype):
    """
    Return the replay kind of a topic ('joy', 'gait_command', 'joint_commands') or None.

    By type and the last components of the name, so any namespace works: any
    sensor_msgs/msg/Joy topic is joy; a sensor_msgs/msg/JointState topic ending in
    gait/command is gait_command, one ending in joint_commands is joint_commands.
    """
    parts = [p for p in topic.split('/') if p]
    if msgtype == JOY_TYPE:
        return 'joy'
    if msgtype == JOINT_STATE_TYPE:
        if parts[-2:] == ['gait', 'command']:
            return 'gait_command'
        if parts[-1:] == ['joint_commands']:
            return 'joint_commands'
    return None


def _listing(topics):
    if not topics:
        return 'the bag has no topics'
    return 'the bag has ' + ', '.join(f'{t} ({typ})' for t, typ in sorted(topics.items()))


def choose_topic(topics, topic=None, kind=None):
    """
    Return (topic, kind, other_inputs) to replay from topics ({name: message type}).

    topic and kind (one of KINDS) choose; otherwise the replayable topics are detected with
    kind_of() and the first kind of PRIORITY that is present wins (joint_commands, then
    gait/command, then joy). Raises BagError when nothing fits, the choice is ambiguous
    (two topics of the kind), the topic is missing or its type does not fit the kind.
    """
    if kind is not None and kind not in KINDS:
        raise BagError(f'kind {kind!r} is not allowed: it must be one of {", ".join(KINDS)}')
    found = {t: kind_of(t, typ) for t, typ in topics.items()}
    if topic is not None:
        if topic not in topics and '/' + topic.lstrip('/') in topics:
            topic = '/' + topic.lstrip('/')
        if topic not in topics:
            raise BagError(f'topic {topic} is not in the bag; {_listing(topics)}')
        msgtype = topics[topic]
        detected = found[topic]
        if kind is None:
            if detected is None:
                raise BagError(f'cannot tell how to replay {topic} ({msgtype}): give --kind '
                               '(joy needs sensor_msgs/msg/Joy, gait_command and '
                               'joint_commands sensor_msgs/msg/JointState)')
            kind = detected
        needed = JOY_TYPE if kind == 'joy' else JOINT_STATE_TYPE
        if msgtype != needed:
            raise BagError(f'topic {topic} is {msgtype}, but {kind} needs {needed}')
        chosen = topic
    else:
        kinds = (kind,) if kind is not None else PRIORITY
        chosen = None
        for k in kinds:
            candidates = sorted(t for t, f in found.items() if f == k)
            if len(candidates) > 1:
                raise BagError(f'the bag has several {KIND_TOPICS[k]} topics '
                               f'({", ".join(candidates)}): choose one with --topic')
            if candidates:
                chosen, kind = candidates[0], k
                break
        if chosen is None:
            wanted = (KIND_TOPICS[kind] if kind is not None
                      else 'joy, gait/command or joint_commands')
            raise BagError(f'no {wanted} topic to replay ({_listing(topics)})')
    others = tuple((t, f) for t, f in sorted(found.items()) if f is not None and t != chosen)
    return chosen, kind, others


def storage_of(path):
    """Return the storage of a bag: 'mcap', 'sqlite3' (or what its metadata.yaml says)."""
    p = pathlib.Path(path)
    if p.is_dir():
        try:
            import yaml
            info = yaml.safe_load((p / 'metadata.yaml').read_text())
            return str(info['rosbag2_bagfile_information']['storage_identifier'])
        except (OSError, ImportError, KeyError, TypeError, ValueError):
            suffixes = {f.suffix for f in p.iterdir()}
            return 'mcap' if '.mcap' in suffixes else 'sqlite3' if '.db3' in suffixes else '?'
    return {'.mcap': 'mcap', '.db3': 'sqlite3', '.bag': 'rosbag1'}.get(p.suffix, '?')


def _plain(msg, kind):
    if kind == 'joy':
        return JoyMessage(tuple(float(a) for a in msg.axes), tuple(int(b) for b in msg.buttons))
    return JointMessage(tuple(str(n) for n in msg.name), tuple(float(v) for v in msg.position),
                        tuple(float(v) for v in msg.velocity))


def _first_line(error):
    text = str(error).strip() or type(error).__name__
    return text.splitlines()[0]


def read_bag(path, topic=None, kind=None):
    """
    Read the input topic of the rosbag2 at path (folder, .mcap or .db3) into a Recording.

    topic / kind: as for choose_topic(). Messages come in receive (log) time order.
    Raises BagError (one line) for a missing path, a file that is not a readable bag
    (UnreadableBag), no topic to replay, an ambiguous choice, or a topic without messages.
    """
    p = pathlib.Path(os.path.expanduser(str(path)))
    if not p.exists():
        raise BagError(f'{path}: no such file or directory')
    if p.is_dir() and not (p / 'metadata.yaml').is_file():
        raise BagError(f'{path}: a folder without metadata.yaml is not a rosbag2 (give the '
                       'bag folder, or one .mcap / .db3 file)')
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    times, messages, undecodable = [], [], 0
    try:
        with AnyReader([p], default_typestore=store) as reader:
            topics: dict = {}
            for conn in reader.connections:
                topics.setdefault(conn.topic, conn.msgtype)
            chosen, chosen_kind, others = choose_topic(topics, topic, kind)
            conns = [c for c in reader.connections if c.topic == chosen]
            for conn, stamp_ns, raw in reader.messages(connections=conns):
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception:  # noqa: B902 - a damaged message: count it, replay the rest
                    undecodable += 1
                    continue
                times.append(int(stamp_ns))
                messages.append(_plain(msg, chosen_kind))
    except BagError:
        raise
    except Exception as e:  # noqa: B902 - rosbags' parsers raise many types on a damaged file
        raise UnreadableBag(f'{path}: cannot read it as a rosbag2 (MCAP or sqlite3): '
                            f'{_first_line(e)}') from None
    if not messages:
        extra = f' ({undecodable} could not be decoded)' if undecodable else ''
        raise BagError(f'topic {chosen} in {path} has no messages{extra}')
    t0 = times[0]
    return Recording(str(path), storage_of(p), chosen, topics[chosen], chosen_kind,
                     tuple((t - t0) * 1e-9 for t in times), tuple(messages), dict(topics),
                     others, undecodable)


def infer_n_segments(recording):
    """Return n_segments from the joint names of a joint_commands recording, or None."""
    if recording.kind != 'joint_commands':
        return None
    highest = 0
    for msg in recording.messages:
        for name in msg.names:
            m = _JOINT_NAME.match(name)
            if m:
                highest = max(highest, int(m.group(1)))
    return highest + 1 if highest else None


def load_teleop_params(name_or_path):
    """
    Return the TeleopParams of a controller config: a name of JOY_CONFIGS or a YAML path.

    The YAML is a ROS 2 parameter file (the teleop_node section, or the only section with
    ros__parameters). Raises ValueError naming the file and what is wrong.
    """
    from snake_common.resources import config_path
    import yaml
    if name_or_path in JOY_CONFIGS:
        path = config_path(f'teleop/{name_or_path}.yaml')
    else:
        path = os.path.expanduser(name_or_path)
        if not os.path.isfile(path):
            raise ValueError(f'joy config {name_or_path!r} is neither one of '
                             f'{", ".join(JOY_CONFIGS)} nor a YAML file')
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise ValueError(f'joy config {path}: {_first_line(e)}') from None
    sections = {k: v for k, v in (data or {}).items()
                if isinstance(v, dict) and isinstance(v.get('ros__parameters'), dict)} \
        if isinstance(data, dict) else {}
    named = [k for k in sections if str(k).rstrip('/').endswith('teleop_node')]
    if named:
        values = sections[named[0]]['ros__parameters']
    elif len(sections) == 1:
        values = next(iter(sections.values()))['ros__parameters']
    else:
        raise ValueError(f'joy config {path}: no teleop_node section with ros__parameters')
    values = {k: v for k, v in values.items() if k not in ('gait_node', 'use_sim_time')}
    try:
        return TeleopParams.from_dict(values)
    except (TypeError, ValueError) as e:
        raise ValueError(f'joy config {path}: {e}') from None


# -- feeding ----------------------------------------------------------------------------------

class ReplayStats:
    """
    What happened to the messages of a replay: used, skipped (by reason), warnings.

    warn: optional callable(text) told about the first occurrence of each skip reason or
    warning (the rest are only counted).
    """

    def __init__(self, total, warn=None):
        """Start with total messages in the topic and nothing counted."""
        self.total = total
        self.used = 0
        self.after_end = 0
        self.skipped: collections.Counter = collections.Counter()
        self.warnings: collections.Counter = collections.Counter()
        self.watchdog_stops_s: list = []
        self.mode_changes = []
        self._warn = warn

    def _tell(self, counter, key, now_s, text):
        counter[key] += 1
        if counter[key] == 1 and self._warn is not None:
            self._warn(f't = {now_s:.2f} s: {text}')

    def skip(self, reason, now_s, text):
        """Count a message left out for reason (a short key); text explains it."""
        self._tell(self.skipped, reason, now_s, text + '; message skipped')

    def warning(self, key, now_s, text):
        """Count a warning; unlike a skip, the message (if any) still applies."""
        self._tell(self.warnings, key, now_s, text)

    def as_dict(self):
        """Return the counts as a JSON-ready dict."""
        return {'in_topic': self.total, 'used': self.used,
                'skipped': int(sum(self.skipped.values())),
                'skipped_by_reason': dict(sorted(self.skipped.items())),
                'not_played_after_end': self.after_end,
                'warnings': dict(sorted(self.warnings.items())),
                'watchdog_stops_s': [round(t, 4) for t in self.watchdog_stops_s],
                'mode_changes': list(self.mode_changes)}


class _Feed:
    """The messages of a recording on the simulation's timeline (start_offset_s + t)."""

    def __init__(self, recording, start_offset_s):
        self.times = [start_offset_s + t for t in recording.times_s]
        self.messages = recording.messages
        self.i = 0

    def next_time(self):
        return self.times[self.i] if self.i < len(self.times) else math.inf

    def pop(self):
        t, msg = self.times[self.i], self.messages[self.i]
        self.i += 1
        return t, msg


class _GaitDriver(GaitLoop):
    """
    Common part of the joy and gait/command drivers: gait_node's loop fed on time.

    It is gait_node's own loop (snake_gait.loop.GaitLoop), ticking at rate_hz: before each
    tick it is handed the messages that arrived by then, at their times; commands set its
    targets and feed its watchdog, which ramps omega to 0 after a silence. run_replay ticks
    it in the in-process pipeline (run_episode(pipeline=True, gait_loop=...)), so its output
    reaches sim_node's loop as joint_commands.
    """

    def __init__(self, recording, gait_params, stats, start_offset_s, command_timeout_s,
                 rate_hz=PIPELINE_RATE_HZ):
        super().__init__(gait_params, GaitNodeSettings(command_timeout_s=command_timeout_s,
                                                       rate_hz=rate_hz))
        self.stats = stats
        self._feed = _Feed(recording, start_offset_s)

    @property
    def targets(self):
        """Return a copy of the generator's omega/alpha/gamma targets."""
        return self.gen.targets

    def tick(self, now_ns):
        """Deliver what arrived by now_ns (node clock, ns), then tick gait_node's loop."""
        now = now_ns * 1e-9
        self._deliver(now)
        tick = super().tick(now_ns)
        if tick.watchdog_stopped:
            self.stats.watchdog_stops_s.append(now)
        return tick

    def _apply(self, values, t):
        # What the loop would log the stats have already counted.
        self.apply(ParsedCommand(values), 'gait/command', t)

    def _deliver(self, now_s):
        while self._feed.next_time() <= now_s + _EPS_S:
            self._on_message(*self._feed.pop())

    def _on_message(self, t, msg):
        raise NotImplementedError      # each driver reads its own kind of message

    def _switch(self, field, cycle, now_s):
        current = getattr(self.gen.params, field)
        target = next_in_cycle(current, cycle)
        try:
            self.set_params(self.gen.params.replace(**{field: target}))
        except ValueError as e:
            self.stats.warning(f'{field}_refused', now_s, f'cannot switch {field} to '
                               f'{target}: {e}')
            return
        self.stats.mode_changes.append({'t_s': round(now_s, 4), 'field': field,
                                        'from': current, 'to': target})


class GaitCommandDriver(_GaitDriver):
    """gait/command messages -> gait_node's rules -> GaitGenerator (a run_episode generator)."""

    def __init__(self, recording, gait_params, stats, start_offset_s=0.0,
                 command_timeout_s=DEFAULT_COMMAND_TIMEOUT_S, rate_hz=PIPELINE_RATE_HZ):
        """Feed recording (kind gait_command) from start_offset_s of sim time on."""
        super().__init__(recording, gait_params, stats, start_offset_s, command_timeout_s,
                         rate_hz)

    def _on_message(self, t, msg):
        parsed = parse_gait_command(msg.names, msg.positions)
        if parsed.error:
            nan = any(isinstance(v, float) and not math.isfinite(v) for v in msg.positions)
            self.stats.skip('non_finite' if nan else 'malformed', t, parsed.error)
            return
        if parsed.unknown:
            self.stats.warning('unknown_names', t, f'gait/command names {list(parsed.unknown)} '
                               'are not gait inputs (omega, alpha, gamma): ignored')
        self.stats.used += 1
        self._apply(parsed.values, t)


class JoyDriver(_GaitDriver):
    """Joy messages -> the teleop core -> gait_node's rules -> GaitGenerator."""

    def __init__(self, recording, gait_params, teleop_params, stats, start_offset_s=0.0,
                 command_timeout_s=DEFAULT_COMMAND_TIMEOUT_S, rate_hz=PIPELINE_RATE_HZ):
        """Feed recording (kind joy) through Teleop(teleop_params)."""
        super().__init__(recording, gait_params, stats, start_offset_s, command_timeout_s,
                         rate_hz)
        self.teleop = Teleop(teleop_params)
        self._tick_period = 1.0 / teleop_params.publish_rate_hz
        self._next_tick = 0.0

    def _deliver(self, now_s):
        # Joy messages and teleop timer ticks in time order, as the node's executor sees them.
        while True:
            t_msg = self._feed.next_time()
            if min(t_msg, self._next_tick) > now_s + _EPS_S:
                return
            if t_msg <= self._next_tick:
                self._on_message(*self._feed.pop())
            else:
                self._handle(self.teleop.on_tick(self._next_tick), self._next_tick)
                self._next_tick += self._tick_period

    def _on_message(self, t, msg):
        if not all(math.isfinite(a) for a in msg.axes):
            # The teleop ignores such a message as if it had not arrived; so does the replay.
            self.stats.skip('non_finite', t, 'Joy message with a NaN or infinite axis')
            return
        self.stats.used += 1
        self._handle(self.teleop.on_joy(msg.axes, msg.buttons, t), t)

    def _handle(self, out, t):
        for problem in out.problems:
            self.stats.warning(problem.key, t, problem.message)
        if out.command is not None:
            c = out.command
            self._apply({'omega': c.omega, 'alpha': c.alpha, 'gamma': c.gamma}, t)
        p = self.teleop.params
        if out.cycle_gait:
            self._switch('gait', p.gait_cycle, t)
        if out.cycle_head_correction:
            self._switch('head_correction', p.head_correction_cycle, t)


def joint_command_problem(names, positions, velocities, known):
    """
    Return (reason, text) for a joint command the simulator must reject, or None.

    The rules sim_node and driver_node keep (snake_gait.commands.parse_joint_targets);
    reason is the counter it is filed under.
    """
    try:
        parse_joint_targets(names, positions, velocities, known)
    except JointCommandRejected as e:
        return e.reason, f'joint_commands rejected: {e}'
    return None


class JointCommandDriver:
    """
    joint_commands messages -> sim_node's loop (snake_sim.physics.loop.SimLoop), no gait.

    deliver(sim_loop, now_s) hands SimLoop.command each message that arrived by sim time
    now_s, as sim_node gets gait_node's joint_commands in sim-owned time: stamped with the
    sim time it was sent at (its receive time on the sim timeline, integer ns). SimLoop
    keeps sim_node's rules: a bad message rejected whole (the targets in force held), a
    message naming any subset of the joints, the command path following each message's
    velocity for command_extrapolation_s and then holding, straight until the first
    message, the pose held after command_timeout_s without messages. The stats count
    what SimLoop rejected, by the reason of the one rule set (parse_joint_targets).
    """

    def __init__(self, recording, stats, start_offset_s=0.0):
        """Feed recording (kind joint_commands) from start_offset_s of sim time on."""
        self.stats = stats
        self._feed = _Feed(recording, start_offset_s)

    def deliver(self, sim_loop, now_s):
        """Hand sim_loop the messages due by sim time now_s (s); return its log lines."""
        log = []
        while self._feed.next_time() <= now_s + _EPS_S:
            t, msg = self._feed.pop()
            rejected = sim_loop.rejected
            stamp_ns = int(round(t * 1e9))
            out = sim_loop.command(msg.names, msg.positions, msg.velocities,
                                   *divmod(stamp_ns, 10**9))
            log.extend(out.log)
            if sim_loop.rejected > rejected:
                problem = joint_command_problem(msg.names, msg.positions, msg.velocities,
                                                sim_loop.index)
                reason, text = problem if problem is not None else (
                    'rejected', 'joint_commands rejected by sim_node')
                self.stats.skip(reason, t, text)
            else:
                self.stats.used += 1
        return log


# -- metrics ----------------------------------------------------------------------------------

def steady_stretch(t, omega, alpha, min_omega=1e-6):
    """
    Return (i0, i1) of the longest stretch (in time) where the gait ran steadily, or None.

    Steady: the gait's live omega and alpha stay exactly constant (their ramps are over)
    and |omega| > min_omega. t (s), omega (rad/s), alpha (rad): per sample.
    """
    t = np.asarray(t, dtype=float)
    omega = np.asarray(omega, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    n = t.size
    if n < 2:
        return None
    change = (np.diff(omega) != 0.0) | (np.diff(alpha) != 0.0)
    starts = np.concatenate([[0], np.flatnonzero(change) + 1])
    ends = np.concatenate([starts[1:] - 1, [n - 1]])
    length = t[ends] - t[starts]
    length[~(np.abs(omega[starts]) > min_omega)] = -1.0
    k = int(np.argmax(length))
    if length[k] <= 0.0:
        return None
    return int(starts[k]), int(ends[k])


class ReplayMetrics:
    """
    A metrics_fn for run_episode: snake-sim's metrics over the right part of a replay.

    With a gait (joy, gait/command): over the longest steady stretch (steady_stretch()),
    whose omega and alpha are the targets of snake_sim.evaluation.metrics' window. Without (a
    joint_commands replay), or if the gait never ran steadily: over span_s (the messages'
    time span) as for omega = 0, so the per-cycle figures and the camera yaw against the
    direction of travel are None. self.over says which, after the call.
    """

    def __init__(self, kind, sim_params, settle_cycles, span_s):
        """span_s: (start, end) of the messages on the sim timeline, s."""
        self.kind = kind
        self.sim_params = sim_params
        self.settle_cycles = settle_cycles
        self.span_s = span_s
        self.over = None

    def __call__(self, series, frames, frame_times):
        """Return the metrics dict of the replay (see the class)."""
        from snake_sim.evaluation.metrics import compute_metrics
        t = series['t']
        stretch = None
        if self.kind != 'joint_commands':
            stretch = steady_stretch(t, series['omega'], series['alpha'])
        if stretch is not None:
            i0, i1 = stretch
            omega, alpha = float(series['omega'][i0]), float(series['alpha'][i0])
            part = {k: v[i0:i1 + 1] for k, v in series.items()}
            basis = 'longest steady stretch of the gait (omega and alpha constant)'
        else:
            i0 = int(np.searchsorted(t, self.span_s[0] - _EPS_S))
            i1 = int(np.searchsorted(t, self.span_s[1] + _EPS_S)) - 1
            i0, i1 = min(i0, t.size - 1), max(min(i1, t.size - 1), min(i0, t.size - 1))
            omega = alpha = 0.0
            part = {k: v[i0:i1 + 1] for k, v in series.items()}
            # No gait values to find cycles with: the omega = 0 rules (no per-cycle figures).
            part['omega'] = np.zeros(i1 - i0 + 1)
            part['alpha'] = np.zeros(i1 - i0 + 1)
            basis = ('span of the joint_commands messages (no gait: no cycles)'
                     if self.kind == 'joint_commands'
                     else 'span of the messages (the gait never ran steadily: no cycles)')
        sp = self.sim_params
        metrics = compute_metrics(part, omega, alpha, sp.body_length_m, sp.physics_rate_hz,
                                  frames, frame_times, self.settle_cycles)
        self.over = {'basis': basis, 'start_s': float(t[i0]), 'end_s': float(t[i1]),
                     'omega_rad_s': omega if stretch is not None else None,
                     'alpha_rad': alpha if stretch is not None else None}
        return metrics


# -- running ----------------------------------------------------------------------------------

@dataclasses.dataclass
class ReplayResult:
    """A replay: its episode (snake_sim.evaluation.episode.EpisodeResult), input and outcome."""

    episode: typing.Any      # an EpisodeResult (snake_sim.evaluation.episode)
    recording: Recording
    stats: ReplayStats
    metrics_over: dict | None
    start_offset_s: float
    settings: dict

    def section(self):
        """Return the 'replay' section of report.json."""
        r = self.recording
        out = {'bag': r.path, 'storage': r.storage, 'topic': r.topic, 'msgtype': r.msgtype,
               'kind': r.kind, 'other_inputs': [{'topic': t, 'kind': k}
                                                for t, k in r.other_inputs],
               'start_offset_s': self.start_offset_s, 'bag_span_s': r.duration_s,
               'duration_s': self.episode.duration_s,
               'messages': dict(self.stats.as_dict(), undecodable=r.undecodable),
               'metrics_over': self.metrics_over, 'settings': dict(self.settings)}
        if r.kind == 'joint_commands':
            out['note'] = ('joint_commands replay: no gait generator ran, so params.gait is '
                           'null, the gait values (omega, alpha, gamma, phase, correction) '
                           "are undefined (NaN in the bag's gait/state), and the per-cycle "
                           'metrics and camera_yaw_vs_travel_deg are null')
        return out


def run_replay(recording, gait_params, sim_params, *, teleop_params=None,
               command_timeout_s=DEFAULT_COMMAND_TIMEOUT_S,
               extrapolation_s=DEFAULT_EXTRAPOLATION_S, start_offset_s=0.0,
               tail_s=DEFAULT_TAIL_S, duration_s=None, camera=False, command_rate_hz=None,
               settle_cycles=1.0, gui=False, progress=None, warn=None, record_topics=False):
    """
    Replay recording into the gait and the simulation; returns a ReplayResult.

    The first message goes to sim time start_offset_s (s), the others follow at their
    receive-time offsets; the run lasts until the last message plus tail_s, or duration_s.
    gait_params: the starting GaitParams (joy, gait/command; for joint_commands only its
    n_segments is used). teleop_params: TeleopParams for joy (default: TeleopParams()).
    command_timeout_s: gait_node's command watchdog (0 disables). extrapolation_s:
    sim_node's command_extrapolation_s (the servo targets follow each joint_commands
    velocity for this long). command_rate_hz: gait_node's rate (joy, gait/command; default
    50 Hz; joint_commands: unused, sim_node takes each message as it comes). camera,
    settle_cycles, gui, progress: as for run_episode. warn: callable(text) told about the
    first of each kind of skipped message or warning. record_topics: keep what the nodes
    would publish (for the run's rosbag2). Raises ValueError for bad arguments.
    """
    from snake_sim.evaluation.episode import run_episode
    from snake_sim.physics.params import SimNodeSettings
    start_offset_s = in_range('start_offset_s', start_offset_s, 0.0, 1e5, unit='s')
    tail_s = in_range('tail_s', tail_s, 0.0, 1e5, unit='s')
    command_timeout_s = in_range('command_timeout_s', command_timeout_s, 0.0, 3600.0,
                                 unit='s (0 disables)')
    extrapolation_s = in_range('extrapolation_s', extrapolation_s, 0.0, 1.0, unit='s')
    last_s = start_offset_s + recording.duration_s
    if duration_s is None:
        duration_s = last_s + tail_s
    duration_s = in_range('duration_s', duration_s, 0.0, 1e5, low_open=True, unit='s')
    if sim_params.n_segments != gait_params.n_segments:
        raise ValueError(f'n_segments: the gait has {gait_params.n_segments} but the '
                         f'simulation {sim_params.n_segments}')
    rate_hz = PIPELINE_RATE_HZ if command_rate_hz is None else in_range(
        'command_rate_hz', command_rate_hz, 1.0, sim_params.physics_rate_hz,
        unit='Hz (up to physics_rate_hz)')
    stats = ReplayStats(len(recording.messages), warn)
    settings = {'command_timeout_s': command_timeout_s, 'tail_s': tail_s,
                'command_rate_hz': rate_hz, 'extrapolation_s': extrapolation_s}
    driver: _GaitDriver | JointCommandDriver
    if recording.kind == 'joy':
        teleop_params = teleop_params if teleop_params is not None else TeleopParams()
        driver = JoyDriver(recording, gait_params, teleop_params, stats, start_offset_s,
                           command_timeout_s, rate_hz)
        settings['teleop'] = dataclasses.asdict(teleop_params)
    elif recording.kind == 'gait_command':
        driver = GaitCommandDriver(recording, gait_params, stats, start_offset_s,
                                   command_timeout_s, rate_hz)
    elif recording.kind == 'joint_commands':
        driver = JointCommandDriver(recording, stats, start_offset_s)
        settings = {'extrapolation_s': extrapolation_s, 'tail_s': tail_s,
                    'sim_command_timeout_s': SimNodeSettings.command_timeout_s}
    else:
        raise ValueError(f'kind = {recording.kind!r} is not allowed: it must be one of '
                         + ', '.join(KINDS))
    end_s = last_s + (extrapolation_s if recording.kind == 'joint_commands' else 0.0)
    metrics = ReplayMetrics(recording.kind, sim_params, settle_cycles,
                            (start_offset_s, min(end_s, duration_s)))
    common = {'camera': camera, 'settle_cycles': settle_cycles, 'gui': gui,
              'real_time': gui, 'progress': progress, 'metrics_fn': metrics,
              'record_topics': record_topics, 'command_extrapolation_s': extrapolation_s}
    if isinstance(driver, JointCommandDriver):
        # sim_node's loop alone, fed the bag's joint_commands.
        episode = run_episode(gait_params, sim_params, duration_s, command_feed=driver,
                              **common)
    else:
        # gait_node's loop (the driver) and sim_node's loop, as the in-process pipeline.
        episode = run_episode(gait_params, sim_params, duration_s, pipeline=True,
                              command_rate_hz=rate_hz, gait_loop=driver, **common)
    stats.after_end = len(recording.messages) - driver._feed.i
    return ReplayResult(episode, recording, stats, metrics.over, start_offset_s, settings)
