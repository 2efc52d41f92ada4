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
The serial link to a servo controller, on its own thread (pyserial, no rclpy).

The owner (driver_node or the CLI) calls submit() with the pulses it wants; the link's
thread sends frames at the frame rate the configuration asks for and the line can carry,
each frame's move time equal to the frame period so the controller interpolates, and no
channel stepping further than its speed limit allows in one frame. Only the newest targets
are ever sent: nothing queues up behind a slow line.

The thread also paces every byte it writes to the line's speed (baud / 10 bytes/s at 8N1),
asks the controller for a heartbeat or the servo positions at query_rate_hz, and handles
faults: a port that cannot be opened is retried with exponential backoff; a write or read
error, or max_missed_replies unanswered queries in a row, closes the port and reconnects;
after every (re)connect, and when a read-back shows the controller was reset (a channel we
drive reads 0, i.e. no pulses), the controller is initialised again (for the SSC-32 that
means plain positions first, since it ignores move times until it has had one).

All waits are bounded: pyserial runs with timeout=0 (non-blocking reads) and a write
timeout, and the thread sleeps on its stop Event.
"""

import collections
import dataclasses
import math
import threading
import time
import typing

from snake_common.fields import field, validate
from snake_common.validation import in_range
from snake_driver.boards import PULSE_PERIOD_S
from snake_driver.commands import step_limit
from snake_driver.node_settings import DriverSettings
from snake_driver.protocols import line_time_s, max_frame_rate_hz, ProtocolError
from snake_driver.protocols import Protocol, Query, QueryResult, StaleReply

# How far ahead of the line's real pace the writer may run (s): the UART's buffer absorbs it,
# so a late wake-up does not cost a frame.
_PACING_SLACK_S = 0.005
# What a link can follow: per channel the time (s, link clock) -> the pulses (us) then.
Source = typing.Callable[[list[float]], typing.Sequence[float]]
# A real controller that was reset reads pulses again once re-initialised; one that still
# reads none after this many re-initialisations in a row is not answering for real.
_MAX_RESETS_IN_ROW = 3
# What a half-duplex query leaves for the servo to start its reply, beyond the bytes' line
# time (our allowance: the LX-16A bus protocol manual gives no response time).
_REPLY_ALLOWANCE_S = 0.002


def _driver_field(name: str) -> typing.Any:
    # One statement of each setting: the field of DriverSettings, its default and metadata.
    f = DriverSettings.__dataclass_fields__[name]
    return dataclasses.field(default=f.default, metadata=f.metadata)


@dataclasses.dataclass(frozen=True)
class LinkConfig:
    """
    How the link talks to the controller.

    port: serial device path; baud: line speed (bit/s); frame_rate_hz: frames per second
    wanted (the line may carry fewer); readback: read servo positions where the protocol
    can; query_rate_hz: heartbeat / read-back queries per second (0 = none);
    reply_timeout_s: how long a reply may take; max_missed_replies: unanswered queries in a
    row that mean the link is lost; min_backoff_s / max_backoff_s: reconnect delays (doubling);
    keepalive_s: resend the held positions this often when nothing changes (0 = never);
    write_timeout_s: pyserial write timeout; bits_per_byte: 10 for 8N1.
    Defaults and ranges are driver_node's (snake_driver.node_settings.DriverSettings) for
    what it sets. Raises ValueError naming the field when a value is out of range.
    """

    # The settings driver_node has: DriverSettings' defaults, ranges and descriptions.
    port: str = _driver_field('port')
    baud: int = _driver_field('baud')
    frame_rate_hz: float = _driver_field('frame_rate_hz')
    readback: bool = _driver_field('readback')
    query_rate_hz: float = _driver_field('query_rate_hz')
    reply_timeout_s: float = _driver_field('reply_timeout_s')
    min_backoff_s: float = _driver_field('reconnect_min_backoff_s')
    max_backoff_s: float = _driver_field('reconnect_max_backoff_s')
    # The link's own (no parameter of the node).
    max_missed_replies: int = field(3, 'unanswered queries in a row that mean the link is '
                                    'lost', '', 1, 1000)
    keepalive_s: float = field(1.0, 'resend the held positions this often when nothing '
                               'changes', 's', 0.0, 3600.0, note='0.0 = never')
    write_timeout_s: float = field(0.5, 'pyserial write timeout', 's', 0.0, 60.0,
                                   low_open=True)
    bits_per_byte: int = field(10, 'bits on the line per byte (10 for 8N1)', '', 7, 12)

    def __post_init__(self) -> None:
        if not isinstance(self.port, str) or not self.port:
            raise ValueError(f'port = {self.port!r} is not allowed: it must be a device path')
        validate(self)
        in_range('max_backoff_s', self.max_backoff_s, self.min_backoff_s, math.inf, unit='s '
                 '(at least min_backoff_s)')


@dataclasses.dataclass(frozen=True)
class LinkStatus:
    """A snapshot of the link for diagnostics and joint_states (see ServoLink.status)."""

    link_up: bool
    state: str
    last_error: str
    reconnects: int
    resets_detected: int
    errors: int
    missed_replies: int
    frames_sent: int
    bytes_sent: int
    bytes_received: int
    frame_rate_hz: float
    tx_bytes_per_s: float
    bytes_per_frame: int
    frame_period_s: float
    frame_rate_limit_hz: float
    speed_limited_frames: int
    sent_pulses: tuple[float | None, ...]
    readback_pulses: tuple[float | None, ...]
    readback_age_s: float           # inf before the first read-back
    controller_errors: int | None
    battery_mv: int | None
    firmware: str
    released: bool


def frame_budget(protocol: Protocol, channels: typing.Sequence[int], frame_rate_hz: float,
                 baud: int, bits_per_byte: int = 10) -> tuple[float, int, int, float]:
    """
    Return (frame_period_s, move_time_ms, bytes_per_frame, frame_rate_limit_hz).

    The period is the longer of 1 / frame_rate_hz and the time one (largest) frame takes
    on the line; the move time equals the period (ms) so the controller interpolates.
    """
    period = 1.0 / frame_rate_hz
    nbytes = protocol.frame_bytes(channels, round(period * 1000.0))
    for _ in range(3):  # the move time's digit count changes the SSC-32 frame length
        period = max(1.0 / frame_rate_hz, line_time_s(nbytes, baud, bits_per_byte))
        nbytes = protocol.frame_bytes(channels, max(1, round(period * 1000.0)))
    period = max(1.0 / frame_rate_hz, line_time_s(nbytes, baud, bits_per_byte))
    return (period, max(1, int(round(period * 1000.0))), nbytes,
            max_frame_rate_hz(nbytes, baud, bits_per_byte))


class _Lost(Exception):
    """The controller stopped answering: close the port and reconnect."""


class ServoLink:
    """
    Sends the newest pulse targets to one controller, on a thread of its own.

    protocol: a snake_driver.protocols.Protocol; channels: the controller channels, in the
    owner's order; hold_pulses: pulses (us) to start from (neutral); max_speed_us_s: each
    channel's speed limit (us/s); config: a LinkConfig. pulse_limits_us: per channel (min_us,
    max_us), the calibration's limits (default: what the protocol takes): every pulse the
    link writes, from any source (targets, easing, a read-back it starts from), is inside
    them. serial_factory (for tests) defaults to serial.Serial; clock defaults to
    time.monotonic (the link paces a physical line, so it uses a monotonic clock, not the
    ROS clock).
    """

    def __init__(self, protocol: Protocol, channels: typing.Sequence[int],
                 hold_pulses: typing.Sequence[float], max_speed_us_s: typing.Sequence[float],
                 config: LinkConfig,
                 serial_factory: typing.Callable[..., typing.Any] | None = None,
                 clock: typing.Callable[[], float] = time.monotonic,
                 pulse_limits_us: typing.Sequence[tuple[float, float]] | None = None) -> None:
        """Set up (the thread starts with start())."""
        self.protocol = protocol
        self.config = config
        self.channels = [int(c) for c in channels]
        n = len(self.channels)
        if not (len(hold_pulses) == n == len(max_speed_us_s)) or n == 0:
            raise ValueError('channels, hold_pulses and max_speed_us_s must have the same, '
                             'non-zero length')
        lo_p, hi_p = protocol.pulse_range_us
        limits = [(lo_p, hi_p)] * n if pulse_limits_us is None else list(pulse_limits_us)
        if len(limits) != n:
            raise ValueError(f'pulse_limits_us has {len(limits)} entries for {n} channels')
        self.pulse_limits_us: list[tuple[float, float]] = []
        for ch, (lo, hi) in zip(self.channels, limits):
            lo, hi = max(float(lo), lo_p), min(float(hi), hi_p)
            if not lo < hi:
                raise ValueError(f'channel {ch}: pulse limits [{lo:g}, {hi:g}] us leave no '
                                 f'room inside what {protocol.name} takes')
            self.pulse_limits_us.append((lo, hi))
        self._clamp_warned: set[int] = set()
        hold_pulses = [self._clamp(i, p) for i, p in enumerate(hold_pulses)]
        self._factory = serial_factory
        self._clock = clock
        self._max_speed = [float(s) for s in max_speed_us_s]
        (self.frame_period_s, self.move_time_ms, self.bytes_per_frame,
         self.frame_rate_limit_hz) = frame_budget(protocol, self.channels,
                                                  config.frame_rate_hz, config.baud,
                                                  config.bits_per_byte)
        # A frame sent at t acts on channel k at t + lead_s[k]: the bytes up to its command
        # on the line, the board's latency, then the move's interpolation where the board has
        # move times (it ends on the target), or half a frame where it sets each target at
        # once and holds it for a frame; and half a pulse period where the servo sees a new
        # width only at each pulse. A width held for a while, centred, neither leads nor lags.
        hi = protocol.pulse_range_us[1]
        in_bytes = protocol.effect_bytes([(c, hi) for c in self.channels], self.move_time_ms)
        hold = self.move_time_ms / 1000.0 if protocol.has_move_time else \
            0.5 * self.frame_period_s
        hold += 0.5 * (PULSE_PERIOD_S.get(protocol.name) or 0.0)
        self.lead_s = [line_time_s(b, config.baud, config.bits_per_byte)
                       + protocol.board_latency_s + hold for b in in_bytes]
        self._source: Source | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._finished = threading.Event()
        self._target = [float(p) for p in hold_pulses]
        self._speed = list(self._max_speed)
        # last pulses sent, unrounded (None: unknown)
        self._exact: list[float | None] = [None] * n
        # last pulses sent, as the controller got them
        self._sent_q: list[float | None] = [None] * n
        self._readback: list[float | None] = [None] * n
        self._readback_t: float | None = None
        # Per channel: when the query of its last read-back was sent (the servo answered
        # about a moment after that); the last moving-state reply as (query sent, moving).
        self._readback_asked_t: list[float] = [-1e9] * n
        self._moving: tuple[float, bool] | None = None
        self._next_settle_t = 0.0
        self._ser: typing.Any = None    # the open serial.Serial (or the test's fake)
        self._was_up = False
        self._state = 'connecting'
        self._last_error = ''
        self._counters: collections.Counter[str] = collections.Counter()
        self._controller_errors: int | None = None
        self._battery_mv: int | None = None
        self._firmware = ''
        self._released = False
        self._reinit = False
        self._shutdown_release: bool | None = None
        self._eased = False
        self._events: collections.deque[tuple[str, str]] = collections.deque(maxlen=200)
        # (t, bytes) of frames sent; of all writes
        self._frame_log: collections.deque[tuple[float, int]] = collections.deque(maxlen=4096)
        self._tx_log: collections.deque[tuple[float, int]] = collections.deque(maxlen=8192)
        self._pending: list[typing.Any] | None = None     # [query, sent_t, buffer]
        self._query_queue: list[Query] = []
        self._next_query_t = 0.0
        self._last_query_t = -1e9
        self._query_deferred = False
        self._next_frame_t = 0.0
        self._line_free_t = 0.0
        self._last_frame_t = -1e9
        self._last_move_t = -1e9
        self._missed_in_row = 0
        self._resets_in_row = 0
        self._thread = threading.Thread(target=self._run, name='snake_driver.link',
                                        daemon=True)

    # ---------------------------------------------------------------- owner's side

    def start(self) -> None:
        """Start the link's thread."""
        self._thread.start()

    def submit(self, pulses_us: typing.Sequence[float],
               max_speed_us_s: typing.Sequence[float] | None = None) -> None:
        """
        Set new targets (us, one per channel): the thread sends the newest at its pace.

        max_speed_us_s: per channel speed limits for getting there (default: the servos' top
        speeds); a limit above the top speed is lowered to it.
        """
        if len(pulses_us) != len(self.channels):
            raise ValueError(f'submit: {len(pulses_us)} pulses for {len(self.channels)} '
                             'channels')
        speeds = self._max_speed if max_speed_us_s is None else \
            [min(float(s), m) for s, m in zip(max_speed_us_s, self._max_speed)]
        clamped = [self._clamp(i, float(p)) for i, p in enumerate(pulses_us)]
        for i, (p, c) in enumerate(zip(pulses_us, clamped)):
            if p != c and i not in self._clamp_warned:
                self._clamp_warned.add(i)
                lo, hi = self.pulse_limits_us[i]
                self._event('warn', f'channel {self.channels[i]}: target {float(p):g} us is '
                            f'outside its limits [{lo:g}, {hi:g}] us: clamped to {c:g} us '
                            '(said once per channel)')
        with self._lock:
            self._source = None
            self._target = clamped
            self._speed = list(speeds)
            self._released = False

    def follow(self, source: Source) -> None:
        """
        Take every frame's targets from source(t) until the next submit().

        source(t) returns the pulses (us, one per channel) the servos should be at when the
        frame takes effect on each: t holds, per channel, send time + lead_s[k] on the link's
        clock (an ActuationChain's pulses_at). They are kept inside the limits, on the grid
        and within the servos' top speeds like submitted ones.
        """
        with self._lock:
            self._source = source
            self._speed = list(self._max_speed)
            self._released = False

    def targets(self) -> list[float]:
        """Return the targets in force (us), inside the pulse limits."""
        with self._lock:
            return list(self._target)

    def reached(self) -> bool:
        """Return True when the controller was last sent the targets in force."""
        return self._reached()

    def _clamp(self, i: int, pulse_us: float) -> float:
        lo, hi = self.pulse_limits_us[i]
        if pulse_us != pulse_us:   # NaN: the owner validates; never let it onto the wire
            target = getattr(self, '_target', None)
            return 0.5 * (lo + hi) if target is None else target[i]
        return min(max(pulse_us, lo), hi)

    def quantize(self, i: int, pulse_us: float) -> float:
        """Return what channel i's controller gets for pulse_us: on its grid, in its limits."""
        lo, hi = self.pulse_limits_us[i]
        q = self.protocol.quantize_us(min(max(pulse_us, lo), hi))
        step = self.protocol.resolution_us
        if q < lo:
            q = self.protocol.quantize_us(q + step)
        elif q > hi:
            q = self.protocol.quantize_us(q - step)
        return q

    def drain_events(self) -> list[tuple[str, str]]:
        """Return and forget the (level, message) events logged since the last call."""
        out = []
        while self._events:
            out.append(self._events.popleft())
        return out

    def status(self) -> LinkStatus:
        """Return a LinkStatus snapshot (safe to call from any thread)."""
        now = self._clock()
        with self._lock:
            frames = [t for t, _n in self._frame_log if now - t <= 1.0]
            tx = sum(n for t, n in self._tx_log if now - t <= 1.0)
            c = self._counters
            return LinkStatus(
                link_up=self._state == 'up', state=self._state, last_error=self._last_error,
                reconnects=c['reconnects'], resets_detected=c['resets'], errors=c['errors'],
                missed_replies=c['missed'], frames_sent=c['frames'], bytes_sent=c['tx'],
                bytes_received=c['rx'], frame_rate_hz=float(len(frames)),
                tx_bytes_per_s=float(tx), bytes_per_frame=self.bytes_per_frame,
                frame_period_s=self.frame_period_s,
                frame_rate_limit_hz=self.frame_rate_limit_hz,
                speed_limited_frames=c['speed_limited'], sent_pulses=tuple(self._sent_q),
                readback_pulses=tuple(self._readback),
                readback_age_s=(now - self._readback_t) if self._readback_t is not None
                else float('inf'),
                controller_errors=self._controller_errors, battery_mv=self._battery_mv,
                firmware=self._firmware, released=self._released)

    def shutdown(self, release: bool = False, timeout_s: float = 3.0) -> bool:
        """
        Let the current targets be reached (ease), optionally stop the pulses, then stop.

        Waits at most timeout_s for the targets to be reached; returns True if they were
        (and the pulses were stopped when release was asked and the protocol can).
        """
        reached = False
        if self._thread.is_alive():
            with self._lock:
                self._shutdown_release = bool(release)
            # Finished is also set when the link went down first: then nothing was eased.
            reached = self._finished.wait(timeout_s) and self._eased
        self.stop()
        return reached

    def stop(self, timeout_s: float = 2.0) -> None:
        """Stop the thread and close the port without moving anything."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        self._close()

    # ---------------------------------------------------------------- the thread

    def _event(self, level: str, message: str) -> None:
        self._events.append((level, message))

    def _set_state(self, state: str, error: str | None = None) -> None:
        with self._lock:
            self._state = state
            if error is not None:
                self._last_error = error

    def _run(self) -> None:
        # Reconnects back off (doubling from min_backoff_s to max_backoff_s) after a failed
        # open and after a loss: a line that comes up and is lost again at once (an echoing
        # line, a controller that resets) is retried ever more slowly, not 3 times a second.
        # Only a link that stayed up for max_backoff_s starts again from min_backoff_s.
        backoff = self.config.min_backoff_s
        up_since: float | None = None
        while not self._stop.is_set():
            if self._ser is None:
                if self._shutdown_release is not None:
                    self._event('warn', 'shutdown with the link down: the servos were left '
                                'where they are')
                    break
                if not self._connect():
                    self._stop.wait(backoff)
                    backoff = min(2.0 * backoff, self.config.max_backoff_s)
                    continue
                up_since = self._clock()
            try:
                if self._step():
                    break
                self._sleep(self._clock())
            except (OSError, _Lost, ValueError) as e:
                # OSError covers serial.SerialException (EIO when a USB adapter goes away).
                self._count('errors')
                if up_since is not None and \
                        self._clock() - up_since >= self.config.max_backoff_s:
                    backoff = self.config.min_backoff_s
                up_since = None
                msg = f'link lost: {e}'
                self._set_state('down', msg)
                self._event('error', f'{msg}; reconnecting in {backoff:g} s')
                self._close()
                self._stop.wait(backoff)
                backoff = min(2.0 * backoff, self.config.max_backoff_s)
        self._close()
        self._finished.set()

    def _count(self, key: str, n: int = 1) -> None:
        with self._lock:
            self._counters[key] += n

    def _open_serial(self) -> typing.Any:
        if self._factory is None:
            import serial
            factory = serial.Serial
        else:
            factory = self._factory
        return factory(port=self.config.port, baudrate=self.config.baud, timeout=0,
                       write_timeout=self.config.write_timeout_s)

    def _connect(self) -> bool:
        """Open the port, check a controller answers, initialise it; False on failure."""
        try:
            self._ser = self._open_serial()
        except (OSError, ValueError) as e:
            msg = f'cannot open {self.config.port}: {e}'
            if self._last_error != msg:
                self._event('warn', f'{msg}; retrying')
            self._set_state('down', msg)
            self._ser = None
            return False
        try:
            self._ser.reset_input_buffer()
            self._pending = None
            self._query_queue = []
            self._line_free_t = self._clock()
            ident = self.protocol.identify(self.channels)
            result = self._transact(ident)
            if result is None:
                raise _Lost(f'no reply to {ident.what} within '
                            f'{self.config.reply_timeout_s:g} s (check power and baud rate)')
            if result.text:
                with self._lock:
                    self._firmware = result.text
            start_from_readback = (not self._was_up and self.protocol.knows_position
                                   and self.config.readback)
            self._initialise(start_from_readback)
        except (OSError, _Lost, ValueError) as e:
            msg = f'{self.config.port} opened but the controller is not usable: {e}'
            if self._last_error != msg:
                self._event('warn', f'{msg}; retrying')
            self._set_state('down', msg)
            self._close()
            return False
        if self._was_up:
            self._count('reconnects')
            self._event('info', f'link to {self.config.port} is back; controller '
                        're-initialised')
        else:
            self._event('info', f'link to {self.config.port} is up ({self.protocol.name}, '
                        f'{self.config.baud} baud)')
        self._was_up = True
        self._set_state('up', '')
        self._missed_in_row = 0
        now = self._clock()
        self._next_frame_t = now
        self._next_query_t = now + 1.0 / self.config.query_rate_hz \
            if self.config.query_rate_hz > 0 else float('inf')
        return True

    def _initialise(self, start_from_readback: bool = False) -> None:
        """Send the protocol's initialisation with positions the servos hold (blocking)."""
        if start_from_readback:
            # A bus servo knows where it is: start from there and ease to the targets.
            got: dict[int, float] = {}
            for query in self.protocol.readback(self.channels):
                r = self._transact(query)
                if r is not None and r.pulses:
                    got.update(r.pulses)
            if len(got) == len(self.channels):
                with self._lock:
                    for i, ch in enumerate(self.channels):
                        # Ease in from where the servo is, but from inside its limits: the
                        # sent pulse differs, so the first frame brings it back in.
                        self._exact[i] = self._clamp(i, got[ch])
                        self._sent_q[i] = self.protocol.quantize_us(got[ch])
                        lo, hi = self.pulse_limits_us[i]
                        if not lo <= got[ch] <= hi:
                            self._event('warn', f'channel {ch} reads {got[ch]:g} us, outside '
                                        f'its limits [{lo:g}, {hi:g}] us: moving it to '
                                        f'{self._exact[i]:g} us first')
                self._reinit = False
                return
        with self._lock:
            start = [self._clamp(i, e if e is not None else t)
                     for i, (e, t) in enumerate(zip(self._exact, self._target))]
        q = [self.quantize(i, p) for i, p in enumerate(start)]
        data = self.protocol.encode_init(list(zip(self.channels, q)), self._max_speed)
        self._write(data, self._clock())
        exact: list[float | None] = list(start)
        sent: list[float | None] = list(q)
        with self._lock:
            self._exact = exact
            self._sent_q = sent
            self._counters['frames'] += 1
            self._frame_log.append((self._clock(), len(data)))
        self._last_frame_t = self._last_move_t = self._clock()
        self._reinit = False

    def _close(self) -> None:
        ser, self._ser = self._ser, None
        self._pending = None
        if ser is not None:
            try:
                ser.close()
            except OSError:
                pass

    def _write(self, data: bytes, now: float) -> None:
        if not data:
            return
        self._ser.write(data)
        with self._lock:
            self._counters['tx'] += len(data)
            self._tx_log.append((now, len(data)))
        self._line_free_t = max(self._line_free_t, now - _PACING_SLACK_S) + \
            line_time_s(len(data), self.config.baud, self.config.bits_per_byte)

    def _read_available(self) -> bytes:
        n = self._ser.in_waiting
        if not n:
            return b''
        data = self._ser.read(n)
        self._count('rx', len(data))
        return data

    def _transact(self, query: Query) -> QueryResult | None:
        """Send query and wait (bounded) for its reply on this thread; None on timeout."""
        self._write(query.request, self._clock())
        if self.protocol.half_duplex:
            self._line_free_t += line_time_s(query.reply_len, self.config.baud,
                                             self.config.bits_per_byte)
        deadline = self._clock() + self.config.reply_timeout_s + line_time_s(
            len(query.request) + query.reply_len, self.config.baud, self.config.bits_per_byte)
        buf = b''
        echoed = False
        while self._clock() < deadline and not self._stop.is_set():
            buf += self._read_available()
            if self._is_echo(query, buf):
                echoed = True
                self._count('echoes')
                buf = buf[len(query.request):]
            done = self._complete(query, buf)
            if done is not None:
                try:
                    return query.decode(done)
                except ProtocolError as e:
                    raise _Lost(f'{e}: bytes that are not a {self.protocol.name} reply (check '
                                'the protocol and the baud rate)') from None
            self._stop.wait(0.001)
        if echoed:
            raise _Lost(f'the line echoes what it is sent ({query.what} came back as sent) '
                        'and nothing answers: a loopback or a terminal, not the controller')
        return None

    @staticmethod
    def _is_echo(query: Query, buf: bytes) -> bool:
        """
        Return True if buf starts with an echo of query's request: an echo is not a reply.

        Text queries (with a terminator), and binary ones whose request differs in length
        from the reply (a binary reply of the same length may equal its request by chance).
        """
        req = query.request
        return bool(req) and buf.startswith(req) and (
            bool(query.terminator) or len(req) != query.reply_len)

    @staticmethod
    def _complete(query: Query, buf: bytes) -> bytes | None:
        """Return the reply bytes if buf holds a whole reply to query, else None."""
        if query.terminator:
            i = buf.find(query.terminator)
            if i >= 0:
                return buf[:i + len(query.terminator)]
            return None
        if len(buf) >= query.reply_len:
            return buf[:query.reply_len]
        return None

    def _step(self) -> bool:
        """Do whatever is due now, then sleep until the next thing; True when finished."""
        now = self._clock()
        self._pump_replies(now)
        if self._reinit and self._pending is None:
            self._resets_in_row += 1
            if self._resets_in_row > _MAX_RESETS_IN_ROW:
                raise _Lost(f'{_MAX_RESETS_IN_ROW} re-initialisations in a row and a driven '
                            'channel still reads no pulses: the replies are not from a '
                            f'working {self.protocol.name} controller')
            self._event('warn', 'controller reset detected (a driven channel reads no '
                        'pulses): re-initialising')
            self._count('resets')
            self._initialise()
        # The last frame's move starts when its last byte is in (the line is free again), not
        # when it was queued: release only after that move has had its move time.
        move_end_t = max(self._last_frame_t, self._line_free_t) + self.move_time_ms / 1000.0
        if self._shutdown_release is not None and self._reached() and \
                now >= move_end_t + _PACING_SLACK_S and not self._settled():
            self._ask_settled(now)
        elif self._shutdown_release is not None and self._reached() and \
                now >= move_end_t + _PACING_SLACK_S:
            if self._shutdown_release and self.protocol.has_release:
                self._write(self.protocol.encode_release(self.channels), now)
                with self._lock:
                    self._released = True
            self._eased = True
            # Closing the port could drop bytes still on their way out: let them go first.
            self._stop.wait(max(0.0, self._line_free_t - self._clock()) + 0.02)
            return True
        # Frames keep their cadence; queries go in the gaps between them (on a half-duplex
        # bus a pending reply holds the next frame back). A query that found no gap for a
        # whole query period goes first: on a saturated line it would otherwise starve.
        want_query = now >= self._next_query_t or bool(self._query_queue)
        starved = want_query and self.config.query_rate_hz > 0 and \
            now - self._last_query_t >= 1.0 / self.config.query_rate_hz
        if starved and self._pending is None and now >= self._line_free_t - _PACING_SLACK_S:
            self._send_query(now)
        half_duplex_busy = self.protocol.half_duplex and self._pending is not None
        if now >= self._next_frame_t and now >= self._line_free_t - _PACING_SLACK_S and \
                not half_duplex_busy:
            self._frame(now)
        self._query_deferred = False
        if want_query and self._pending is None:
            now = self._clock()
            if now < self._line_free_t - _PACING_SLACK_S:
                pass                        # the line is busy: _sleep wakes when it is free
            elif self._query_fits(now):
                self._send_query(now)
            else:
                self._query_deferred = True
        return False

    def _query_fits(self, now: float) -> bool:
        """Return True if the next query (and on a half-duplex bus its reply) fits the gap."""
        query = self._query_queue[0] if self._query_queue else self._round()[0]
        n = len(query.request) + (query.reply_len if self.protocol.half_duplex else 0)
        needed = line_time_s(n, self.config.baud, self.config.bits_per_byte)
        if self.protocol.half_duplex:
            needed += _REPLY_ALLOWANCE_S
        return now + needed <= self._next_frame_t

    def _settled(self) -> bool:
        """
        Return True when the controller says the last move has ended, or cannot say.

        The move time is what the link asked for, not what happened: a loaded servo lags it,
        and a USB adapter may hold the last frame for its latency timer. A servo released
        mid-move drops the body where it is, so where the controller can tell (a bus
        servo's position, a board's moving state), the link asks, after the last frame.
        """
        if not self.protocol.settle_queries(self.channels):
            return True
        if self.protocol.knows_position:
            return not self._unsettled()
        after = self._last_move_t
        return self._moving is not None and self._moving[0] > after and not self._moving[1]

    def _unsettled(self) -> list[int]:
        """
        Return the servos (indices) not yet read where they were sent since the last move.

        Oldest read first: the next settle round asks these only, so that a missed reply
        (a loaded machine, a noisy bus) delays the end of the ease but never starves the
        servos at the end of the bus, as restarting every round at the first servo did.
        """
        after = self._last_move_t
        tol = self.protocol.settle_tolerance_us
        with self._lock:
            rows = list(zip(self._readback_asked_t, self._readback, self._sent_q))
        left = [i for i, (t, r, s) in enumerate(rows)
                if not (t > after and r is not None and s is not None and abs(r - s) <= tol)]
        return sorted(left, key=lambda i: rows[i][0])

    def _ask_settled(self, now: float) -> None:
        """
        Queue the settle queries in place of any others (at most once a frame period).

        The settle queries go before the periodic round's: on a loaded machine a round of
        16 read-backs can take longer than its period, and waiting for an empty queue then
        left the settle to the round's reads, a servo missed in it a whole round late.
        """
        if self._pending is None and now >= self._next_settle_t \
                and now >= self._line_free_t - _PACING_SLACK_S:
            channels = self.channels
            if self.protocol.knows_position:
                channels = [self.channels[i] for i in self._unsettled()]
            self._query_queue = self.protocol.settle_queries(channels)
            self._next_settle_t = now + max(self.frame_period_s, 0.02)
            self._send_query(now)

    def _reached(self) -> bool:
        with self._lock:
            target = [self.quantize(i, t) for i, t in enumerate(self._target)]
            return list(self._sent_q) == target

    def _frame(self, now: float) -> None:
        dt = self.frame_period_s
        with self._lock:
            source = self._source
        if source is not None:
            pulses = source([now + lead for lead in self.lead_s])
            with self._lock:
                if self._source is source:     # not replaced by a submit() meanwhile
                    self._target = [self._clamp(i, float(p)) for i, p in enumerate(pulses)]
        with self._lock:
            target = list(self._target)
            speed = list(self._speed)
        steps = [s * dt for s in speed]
        nxt = [self._clamp(i, p) for i, p in enumerate(step_limit(self._exact, target, steps))]
        q = [self.quantize(i, p) for i, p in enumerate(nxt)]
        keepalive = self.config.keepalive_s > 0 and \
            now - self._last_frame_t >= self.config.keepalive_s
        moved = q != self._sent_q
        if moved or keepalive:
            limited = any(e is not None and abs(t - e) > s + 1e-9
                          for e, t, s in zip(self._exact, target, steps))
            data = self.protocol.encode_move(list(zip(self.channels, q)), self.move_time_ms)
            self._write(data, now)
            exact: list[float | None] = list(nxt)
            sent: list[float | None] = list(q)
            with self._lock:
                self._exact = exact
                self._sent_q = sent
                self._counters['frames'] += 1
                if limited:
                    self._counters['speed_limited'] += 1
                self._frame_log.append((now, len(data)))
            self._last_frame_t = now
            if moved:   # a keepalive resends the held pulses: no new move
                self._last_move_t = now
        # Keep a steady cadence; after a stall, restart it from now rather than bursting.
        self._next_frame_t = max(self._next_frame_t + dt, now - dt + 1e-9)
        if self._next_frame_t <= now:
            self._next_frame_t = now + dt

    def _round(self) -> list[Query]:
        """Return one round of the periodic queries: heartbeat and/or read-back."""
        queries = []
        if not (self.config.readback and self.protocol.has_readback) or \
                self.protocol.heartbeat_with_readback:
            queries.append(self.protocol.heartbeat(self.channels))
        if self.config.readback and self.protocol.has_readback:
            queries += self.protocol.readback(self.channels)
        return queries

    def _send_query(self, now: float) -> None:
        if not self._query_queue:
            self._query_queue = self._round()
            self._next_query_t = max(self._next_query_t + 1.0 / self.config.query_rate_hz,
                                     now)
        self._last_query_t = now
        query = self._query_queue.pop(0)
        self._write(query.request, now)
        if self.protocol.half_duplex:
            self._line_free_t += line_time_s(query.reply_len, self.config.baud,
                                             self.config.bits_per_byte)
        self._pending = [query, now, b'']

    def _pump_replies(self, now: float) -> None:
        data = self._read_available()
        if self._pending is None:
            # Nothing asked: unsolicited bytes (an LSC board's action-group report) are
            # dropped.
            return
        query, sent_t, buf = self._pending
        buf += data
        if self._is_echo(query, buf):     # an echo is not a reply: wait for the reply
            self._count('echoes')
            buf = buf[len(query.request):]
        reply = self._complete(query, buf)
        if reply is not None:
            try:
                result = query.decode(reply)
            except StaleReply:
                # The late answer to a query that timed out: drop it, wait for this one's.
                self._pending[2] = buf[len(reply):]
                return
            except ProtocolError as e:
                # Garbage is no sign of life: it counts like a missed reply, so a line that
                # only ever answers garbage goes down instead of staying "up".
                self._pending = None
                self._missed_in_row += 1
                self._count('errors')
                self._set_state('up', f'bad reply: {e}')
                self._event('warn', f'bad reply from the controller: {e}')
                self._ser.reset_input_buffer()
                if self._missed_in_row >= self.config.max_missed_replies:
                    raise _Lost(f'{self._missed_in_row} replies in a row were not valid '
                                f'{self.protocol.name} replies (last: {e}): check the '
                                'protocol and the baud rate') from None
                return
            self._pending = None
            self._missed_in_row = 0
            self._handle(result, now, sent_t)
            if self._last_error.startswith(('no reply', 'bad reply')):
                self._set_state('up', '')   # a healthy reply again: the warning is over
            return
        self._pending[2] = buf
        timeout = self.config.reply_timeout_s + line_time_s(
            len(query.request) + query.reply_len, self.config.baud, self.config.bits_per_byte)
        if now - sent_t > timeout:
            # The rest of the round goes on (a read-back of many bus servos would otherwise
            # start again at the first one after each miss, and never read the last ones).
            self._pending = None
            self._missed_in_row += 1
            self._count('missed')
            self._count('errors')
            self._set_state('up', f'no reply to {query.what}')
            self._ser.reset_input_buffer()
            if self._missed_in_row >= self.config.max_missed_replies:
                raise _Lost(f'{self._missed_in_row} queries in a row unanswered '
                            f'(last: {query.what})')

    def _handle(self, result: QueryResult, now: float, sent_t: float | None = None) -> None:
        asked_t = now if sent_t is None else sent_t
        if result.moving is not None:
            self._moving = (asked_t, result.moving)
        if result.pulses:
            reset = False
            with self._lock:
                for i, ch in enumerate(self.channels):
                    if ch in result.pulses:
                        self._readback[i] = result.pulses[ch]
                        self._readback_asked_t[i] = asked_t
                        if result.pulses[ch] == 0.0 and self._sent_q[i] and \
                                not self._released:
                            reset = True
                self._readback_t = now
            if reset:
                self._reinit = True
            elif len(result.pulses) == len(self.channels):
                self._resets_in_row = 0
        if result.controller_errors is not None:
            with self._lock:
                self._controller_errors = result.controller_errors
            if result.controller_errors:
                from snake_driver.protocols import maestro_error_text
                self._count('errors')
                self._event('warn', 'controller reports errors: '
                            + maestro_error_text(result.controller_errors))
        if result.battery_mv is not None:
            with self._lock:
                self._battery_mv = result.battery_mv

    # ---------------------------------------------------------------- driven by its owner
    # The simulation runs this same link on its own clock, without the thread: connect once,
    # then poll() whenever the clock reaches wake_s().

    def connect_now(self) -> bool:
        """Connect and initialise the controller on the caller's thread; True when up."""
        return self._connect()

    def poll(self) -> None:
        """Do whatever is due at the link's clock now (frames, queries, replies)."""
        self._step()

    def wake_s(self) -> float:
        """Return the clock time when poll() next has something to do."""
        return self._wake(self._clock())

    def _wake(self, now: float) -> float:
        if self._pending is not None:
            # A reply is awaited: no query goes before it is in (nor, on a half-duplex bus,
            # a frame). Wake when its last byte is due on the line, then every millisecond
            # until it is in or times out; a queued query or a held frame must not make the
            # link spin meanwhile.
            frame_t = math.inf if self.protocol.half_duplex else self._next_frame_t
            reply_t = self._line_free_t if self._line_free_t > now else now + 0.001
            wake = min(frame_t, reply_t, now + 0.02)
            return max(wake, self._line_free_t - _PACING_SLACK_S)
        query_t = now if self._query_queue else self._next_query_t
        if self._query_deferred:
            query_t = self._next_frame_t    # it goes in the gap after the next frame
        wake = min(self._next_frame_t, query_t, now + 0.02)
        return max(wake, self._line_free_t - _PACING_SLACK_S)

    def _sleep(self, now: float) -> None:
        wake = self._wake(now)
        if wake > now:
            self._stop.wait(min(wake - now, 0.02))
