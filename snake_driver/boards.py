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
The servo controllers as devices: bytes in, replies and output pulses out (no I/O, no rclpy).

One model per board the driver speaks to (snake_driver.protocols), parsing the host's bytes
as the vendor's manual says, answering the queries the driver makes, and giving each
channel's output pulse at any time, moved as that controller moves it:

- Ssc32Board: Lynxmotion SSC-32 / SSC-32U user guide (ASCII, `<cr>` terminated). A line
  `#<ch>P<pw>[S<spd>]... [T<ms>]` is a group move: every channel of the line starts now and
  arrives together, after T ms or after the slowest channel's S (us/s), whichever is
  longer. Until a channel has had a pulse the board does not know where the servo is, so T
  and S are ignored and it jumps. `Q` answers '.' / '+', `QP<ch>` the pulse / 10 us,
  `VER` the firmware string. P0 stops a channel's pulses.
- MaestroBoard: Pololu Maestro Servo Controller user's guide, serial commands (compact,
  Pololu and Mini SSC protocols). Targets in 0.25 us; Set Speed in (0.25 us) / (10 ms);
  Set Acceleration in (0.25 us) / (10 ms) / (80 ms), the channel's speed ramping up and
  down in 10 ms steps; Get Position, Get Moving State, Get Errors. Targets are clamped to
  each channel's range (Maestro Control Center settings).
- LscBoard: Hiwonder / LewanSoul LSC-16 / LSC-32 communication protocol: CMD_SERVO_MOVE
  (all servos of a frame arrive together after its time, ms), CMD_GET_BATTERY_VOLTAGE (mV).
- Lx16aBoard: Hiwonder / LewanSoul LX-16A bus servo communication protocol:
  SERVO_MOVE_TIME_WRITE (each servo moves linearly to the position over the time, ms),
  SERVO_POS_READ, SERVO_VIN_READ, SERVO_LOAD_OR_UNLOAD_WRITE; bad checksums ignored.
  Positions are given as the driver's equivalent pulse, 500 + 2 * position us.

The API every board shares:

    board = make_board('ssc32', baud=115200)          # or Ssc32Board(...), ...
    replies = board.feed(data, now_s)                 # host bytes written at now_s
    board.pulse_us(channel, t_s)                      # output pulse at t_s, us (0 = none)
    board.reset()                                     # power cycle

Timing. feed(data, now_s) takes bytes the host wrote at now_s (s, any monotonic clock).
With baud set, the bytes occupy the line for 10 bits each (8N1) from max(now_s, the end
of the previous bytes); a command takes effect when its last byte is in, plus the board's
processing latency (latency_s: none of the four manuals gives one, so 0 by default). The
replies returned by feed are computed at that time of effect; reply_done_s then holds the
time the last reply byte would be on the host's side (the pty layer may write them then
or at once). baud=None (the default): no line time, a command takes effect at now_s (the
driver tests' emulators). pulse_period_s set: the servo sees a new width only at the start
of each pulse (multiples of the period, 20 ms on the SSC-32, the Maestro's default period
and the LSC boards), so pulse_us gives the width of the last pulse started (the pulses
start at pulse_phase_s + k periods, default 0); None: the continuous width. Motion is
kept as a short history of segments, so pulse_us for any time after the last reset is right
even when a later command was already fed.

SimulatedBoard puts a board and a calibration (snake_driver.calibration) together for the
simulation: feed(data, now_s) -> replies, and joint_targets(t_s) -> the joint angle (rad,
NaN where the servo gets no pulse) each servo is driven to at t_s, in the calibration's
joint order. Both the pty bridge (snake_sim.hil.serial_bridge) and an in-process path
call it.
"""

import collections
import dataclasses
import math
import re
import typing

from snake_driver.calibration import Calibration

BITS_PER_BYTE = 10            # 8N1: start, 8 data bits, stop
HISTORY = 16                  # motion segments kept per channel


@dataclasses.dataclass
class _Segment:
    t0: float
    start_us: float
    target_us: float
    duration_s: float

    def at(self, t: float) -> float:
        if self.duration_s <= 0.0 or t >= self.t0 + self.duration_s:
            return self.target_us
        if t <= self.t0:
            return self.start_us
        f = (t - self.t0) / self.duration_s
        return self.start_us + f * (self.target_us - self.start_us)


class ServoTrack:
    """
    One channel's pulse over time: jumps, timed linear moves, moves at a speed (us, s).

    A pulse of 0 means no pulses (a limp servo, or a channel the controller never drove).
    The last HISTORY segments are kept, so position(t) is right for a t before the last
    command's start (the line and latency delay commands past the time they were fed).
    """

    def __init__(self, pulse_us: float = 0.0) -> None:
        """Start at pulse_us with no motion."""
        self._segs: collections.deque[_Segment] = collections.deque(maxlen=HISTORY)
        self._segs.append(_Segment(-math.inf, float(pulse_us), float(pulse_us), 0.0))

    def _seg(self, t: float) -> _Segment:
        for s in reversed(self._segs):
            if s.t0 <= t:
                return s
        return self._segs[0]

    @property
    def target_us(self) -> float:
        """Return the target of the newest move, us."""
        return self._segs[-1].target_us

    def position(self, now: float) -> float:
        """Return the pulse (us) at time now (s)."""
        return self._seg(now).at(now)

    def moving(self, now: float) -> bool:
        """Return True while a timed move is under way at now."""
        s = self._seg(now)
        return s.duration_s > 0.0 and now < s.t0 + s.duration_s

    def jump(self, pulse_us: float, now: float) -> None:
        """Go to pulse_us at once."""
        self.move(pulse_us, now, 0.0)

    def move(self, pulse_us: float, now: float, duration_s: float) -> None:
        """Move from where the servo is at now to pulse_us in duration_s (0: at once)."""
        start = self.position(now)
        while len(self._segs) > 1 and self._segs[-1].t0 > now:
            self._segs.pop()     # a command fed late replaces motion planned after it
        self._segs.append(_Segment(now, start, float(pulse_us), max(0.0, duration_s)))

    def move_at_speed(self, pulse_us: float, now: float, speed_us_s: float) -> None:
        """Move to pulse_us at speed_us_s (0: at once)."""
        start = self.position(now)
        dur = abs(pulse_us - start) / speed_us_s if speed_us_s else 0.0
        self.move(pulse_us, now, dur)


class Board:
    """What every board shares: the line timing, a byte buffer, logs and channels."""

    def __init__(self, channels: int, baud: int | None = None, latency_s: float = 0.0,
                 pulse_period_s: float | None = None, pulse_phase_s: float = 0.0) -> None:
        """
        Power up. baud None: no line time; pulse_period_s None: a continuous width.

        pulse_phase_s: when the pulses start, s (a pulse starts at pulse_phase_s + k
        pulse_period_s): the controller's own pulse train, whose phase against the host's
        clock is whatever it is on a robot.
        """
        if baud is not None and baud <= 0:
            raise ValueError(f'baud must be > 0, got {baud}')
        if latency_s < 0.0 or not math.isfinite(latency_s):
            raise ValueError(f'latency_s must be a finite number >= 0, got {latency_s}')
        if pulse_period_s is not None and not pulse_period_s > 0.0:
            raise ValueError(f'pulse_period_s must be > 0, got {pulse_period_s}')
        if not math.isfinite(pulse_phase_s):
            raise ValueError(f'pulse_phase_s must be a finite number, got {pulse_phase_s}')
        self.n_channels = channels
        self.baud = baud
        self.latency_s = latency_s
        self.pulse_period_s = pulse_period_s
        self.pulse_phase_s = float(pulse_phase_s)
        self.log: list[dict[str, typing.Any]] = []
        self.line_free_s = -math.inf
        self.reply_done_s = -math.inf
        self.resets = -1
        self.reset()

    def reset(self, now_s: float | None = None) -> None:
        """Power-cycle at now_s (s; None: time.monotonic()): forget the partial input."""
        self._buf = b''
        self.resets += 1

    def byte_s(self) -> float:
        """Return one byte's time on the line, s (0 without a baud rate)."""
        return BITS_PER_BYTE / self.baud if self.baud else 0.0

    def feed(self, data: bytes, now_s: float) -> bytes:
        """Take bytes the host wrote at now_s (s); return the reply bytes."""
        if not self.baud:
            out = self._feed(data, now_s + self.latency_s)
            self.reply_done_s = now_s + self.latency_s
            return out
        # Byte by byte: each command takes effect when its own last byte is in.
        tb = self.byte_s()
        t = max(now_s, self.line_free_s)
        out = b''
        for b in data:
            t += tb
            reply = self._feed(bytes((b,)), t + self.latency_s)
            if reply:
                out += reply
                self.reply_done_s = t + self.latency_s + len(reply) * tb
        self.line_free_s = t
        return out

    def _feed(self, data: bytes, now: float) -> bytes:
        raise NotImplementedError

    def _sample_s(self, t: float) -> float:
        if self.pulse_period_s is None:
            return t
        return self.pulse_start_s(t)

    def pulse_start_s(self, t: float) -> float:
        """Return when the last pulse started at t (s); t itself without a pulse period."""
        if self.pulse_period_s is None:
            return t
        p, ph = self.pulse_period_s, self.pulse_phase_s
        return math.floor((t - ph) / p + 1e-9) * p + ph

    def pulse_us(self, channel: int, now_s: float) -> float:
        """Return channel's output pulse (us) at now_s; 0.0 when it sends no pulses."""
        return self._position(channel, self._sample_s(now_s))

    def _position(self, channel: int, t: float) -> float:
        raise NotImplementedError

    def position_us(self, channel: int, now: float | None = None) -> float:
        """Return channel's pulse at now (default: time.monotonic()), us: the tests' name."""
        if now is None:
            import time
            now = time.monotonic()
        return self.pulse_us(channel, now)


class PulseBoard(Board):
    """A board with channels that hold a pulse (SSC-32, LSC)."""

    def __init__(self, channels: int, **timing: typing.Any) -> None:
        """Power up: no channel has a pulse."""
        self.errors: list[str] = []
        super().__init__(channels, **timing)

    def reset(self, now_s: float | None = None) -> None:
        """Power-cycle: every channel loses its pulse (and the board forgets positions)."""
        self.servos = [ServoTrack(0.0) for _ in range(self.n_channels)]
        super().reset(now_s)

    def _position(self, channel: int, t: float) -> float:
        return self.servos[channel].position(t)


# --------------------------------------------------------------------------------------
# Lynxmotion SSC-32 / SSC-32U

_TOKEN = re.compile(r'(#)(\d+)|(PO)(-?\d+)|([PST])(-?\d+)|(QP)(\d+)|(VER)|(Q)|([LH])')


class Ssc32Board(PulseBoard):
    """An SSC-32U with 32 channels; log records every parsed line."""

    firmware = 'SSC32-V2.50USB'

    def __init__(self, channels: int = 32, **timing: typing.Any) -> None:
        """Power up: no channel has a pulse."""
        super().__init__(channels, **timing)

    def _feed(self, data: bytes, now: float) -> bytes:
        out = b''
        self._buf += data
        while b'\r' in self._buf:
            line, self._buf = self._buf.split(b'\r', 1)
            out += self._line(line, now)
        return out

    def _line(self, raw: bytes, now: float) -> bytes:
        if b'\x1b' in raw:
            self.log.append({'t': now, 'kind': 'cancel'})
            return b''
        text = raw.decode('ascii', errors='replace').upper()
        text = text.replace(' ', '').replace('\t', '').replace('\n', '')
        if not text:
            return b''
        tokens, pos = [], 0
        for m in _TOKEN.finditer(text):
            if m.start() != pos:
                break
            tokens.append(m)
            pos = m.end()
        if pos != len(text):
            self.errors.append(f'cannot parse {text!r} at {pos}')
            return b''
        kinds = [next(g for g in m.groups() if g is not None) for m in tokens]
        if kinds == ['VER']:
            self.log.append({'t': now, 'kind': 'ver'})
            return self.firmware.encode('ascii') + b'\r'
        if kinds == ['Q']:
            moving = any(s.moving(now) for s in self.servos)
            self.log.append({'t': now, 'kind': 'q'})
            return b'+' if moving else b'.'
        if kinds and all(k == 'QP' for k in kinds):
            chans = [int(m.group(8)) for m in tokens]
            if any(c >= self.n_channels for c in chans):
                self.errors.append(f'channel out of range in {text!r}')
                return b''
            self.log.append({'t': now, 'kind': 'qp', 'channels': chans})
            return bytes(min(255, int(self.servos[c].position(now)) // 10) for c in chans)
        if kinds and kinds[0] == '#':
            return self._group(tokens, now, text)
        self.errors.append(f'unknown command {text!r}')
        return b''

    def _group(self, tokens: list[re.Match[str]], now: float, text: str) -> bytes:
        moves: dict[int, dict[str, typing.Any]] = {}
        time_ms, ch = None, -1
        for m in tokens:
            if m.group(1):
                ch = int(m.group(2))
                if ch >= self.n_channels:
                    self.errors.append(f'channel {ch} out of range in {text!r}')
                    return b''
            elif m.group(5) == 'P':
                moves[ch] = {'pw': int(m.group(6)), 'spd': None}
            elif m.group(5) == 'S':
                if ch not in moves:
                    self.errors.append(f'S without P in {text!r}')
                    return b''
                moves[ch]['spd'] = int(m.group(6))
            elif m.group(5) == 'T':
                time_ms = int(m.group(6))
            elif m.group(3) or m.group(11):
                pass  # position offsets and discrete outputs: not modelled
            else:
                self.errors.append(f'unexpected {m.group(0)!r} in a group move {text!r}')
                return b''
        jumped, duration = set(), (time_ms or 0) / 1000.0
        for c, mv in moves.items():
            start = self.servos[c].position(now)
            pw = mv['pw']
            pw = 0 if pw == 0 else min(max(pw, 500), 2500)
            mv['pw'] = pw
            if mv['spd'] and start:
                duration = max(duration, abs(pw - start) / mv['spd'])
        for c, mv in moves.items():
            if mv['pw'] == 0 or self.servos[c].position(now) == 0.0:
                # No pulse yet (power-up, reset, or P0): T and S are ignored, it jumps.
                self.servos[c].jump(mv['pw'], now)
                jumped.add(c)
            else:
                self.servos[c].move(mv['pw'], now, duration)
        targets = {c: mv['pw'] for c, mv in moves.items()}
        self.log.append({'t': now, 'kind': 'move', 'targets': targets, 'time_ms': time_ms,
                         'jumped': jumped, 'text': text})
        return b''

    def moves(self) -> list[dict[str, typing.Any]]:
        """Return the logged group moves."""
        return [e for e in self.log if e['kind'] == 'move']


# --------------------------------------------------------------------------------------
# Pololu Maestro

_DATA_LEN = {0x84: 3, 0x87: 3, 0x89: 3, 0x90: 1, 0x93: 0, 0xA1: 0, 0xA2: 0, 0xA4: 0,
             0xFF: 2}
PROTOCOL_ERROR = 1 << 4
MAESTRO_TICK_S = 0.01         # the time base of Set Speed and Set Acceleration


class _RampedChannel:
    """
    A Maestro channel with an acceleration limit: speed ramps in 10 ms steps (0.25 us units).

    Speed and acceleration as the user's guide gives them: speed in (0.25 us) / (10 ms),
    acceleration in (0.25 us) / (10 ms) / (80 ms); the speed falls again near the target
    so that the channel stops there. Evaluated forward in time only.
    """

    def __init__(self, pulse_us: float, t: float) -> None:
        self.pos_q = pulse_us * 4.0
        self.vel_q = 0.0              # quarter-us per tick
        self.target_q = self.pos_q
        self.t = t

    def advance(self, t: float, speed: int, accel: int) -> None:
        a = accel / 8.0               # per tick, per tick (80 ms = 8 ticks)
        while self.t + MAESTRO_TICK_S <= t + 1e-12:
            self.t += MAESTRO_TICK_S
            d = self.target_q - self.pos_q
            if d == 0.0:
                self.vel_q = 0.0
                continue
            vmax = float(speed) if speed else math.inf
            v_stop = math.sqrt(2.0 * a * abs(d))       # still able to stop at the target
            want = math.copysign(min(vmax, v_stop), d)
            self.vel_q += min(max(want - self.vel_q, -a), a)
            if abs(self.vel_q) >= abs(d) and self.vel_q * d > 0.0:
                self.pos_q, self.vel_q = self.target_q, 0.0
            else:
                self.pos_q += self.vel_q


class MaestroBoard(Board):
    """
    A Mini Maestro 24 (or a Micro Maestro 6 with channels=6: no Set Multiple Targets).

    min_us / max_us: the channel range set in the Maestro Control Center (the factory
    default is 992 .. 2000 us; the driver's docs ask for a wider range).
    """

    def __init__(self, channels: int = 24, device_number: int = 12, min_us: float = 500.0,
                 max_us: float = 2500.0, **timing: typing.Any) -> None:
        """Power up: every channel off, speeds and accelerations unlimited."""
        self.device_number = device_number
        self.min_q = int(min_us * 4)
        self.max_q = int(max_us * 4)
        self.errors = 0
        super().__init__(channels, **timing)

    def reset(self, now_s: float | None = None) -> None:
        """Power-cycle: targets 0 (no pulses), speed limits back to 0, errors cleared."""
        self.servos = [ServoTrack(0.0) for _ in range(self.n_channels)]
        self.ramps: dict[int, _RampedChannel] = {}
        self.speed = [0] * self.n_channels
        self.accel = [0] * self.n_channels
        self.errors = 0
        self._packet: dict[str, typing.Any] | None = None
        super().reset(now_s)

    def _position(self, channel: int, t: float) -> float:
        ramp = self.ramps.get(channel)
        if ramp is not None and t >= ramp.t:
            ramp.advance(t, self.speed[channel], self.accel[channel])
            return ramp.pos_q / 4.0
        return self.servos[channel].position(t)

    def _moving(self, channel: int, t: float) -> bool:
        ramp = self.ramps.get(channel)
        if ramp is not None:
            ramp.advance(t, self.speed[channel], self.accel[channel])
            return ramp.pos_q != ramp.target_q
        return self.servos[channel].moving(t)

    def _feed(self, data: bytes, now: float) -> bytes:
        out = b''
        for b in data:
            if b & 0x80:
                if self._packet is not None:
                    self.errors |= PROTOCOL_ERROR
                if b in _DATA_LEN or b == 0x9F or b == 0xAA:
                    self._packet = {'cmd': b, 'data': [], 'pololu': False}
                    if _DATA_LEN.get(b) == 0:
                        out += self._maybe_run(now)
                else:
                    self.errors |= PROTOCOL_ERROR
                    self._packet = None
                continue
            p = self._packet
            if p is None:
                self.errors |= PROTOCOL_ERROR
                continue
            p['data'].append(b)
            if p['cmd'] == 0xAA:
                if len(p['data']) == 2:
                    dev, cmd = p['data']
                    cmd |= 0x80
                    if cmd not in _DATA_LEN and cmd != 0x9F:
                        self.errors |= PROTOCOL_ERROR
                        self._packet = None
                        continue
                    self._packet = {'cmd': cmd, 'data': [], 'pololu': True, 'dev': dev}
                    out += self._maybe_run(now)
                continue
            out += self._maybe_run(now)
        return out

    def _maybe_run(self, now: float) -> bytes:
        p = self._packet
        assert p is not None
        cmd, d = p['cmd'], p['data']
        if cmd == 0x9F:
            if len(d) < 2 or len(d) < 2 + 2 * d[0]:
                return b''
        elif len(d) < _DATA_LEN[cmd]:
            return b''
        self._packet = None
        if p['pololu'] and p['dev'] != self.device_number:
            return b''  # addressed to another device on the line
        return self._run(cmd, d, now, p['pololu'])

    def _channel(self, ch: int) -> bool:
        if ch >= self.n_channels:
            self.errors |= PROTOCOL_ERROR
            return False
        return True

    def _target(self, ch: int, q: int, now: float) -> None:
        if q != 0:
            q = min(max(q, self.min_q), self.max_q)
        here = self._position(ch, now)
        track = self.servos[ch]
        if q == 0 or here == 0.0:
            track.jump(q / 4.0, now)
            self.ramps.pop(ch, None)
        elif self.accel[ch]:
            ramp = self.ramps.get(ch)
            if ramp is None:
                ramp = self.ramps[ch] = _RampedChannel(here, now)
            ramp.advance(now, self.speed[ch], self.accel[ch])
            ramp.target_q = float(q)
        else:
            self.ramps.pop(ch, None)
            if track.position(now) != here:
                track.jump(here, now)
            track.move_at_speed(q / 4.0, now, self.speed[ch] * 25.0)  # 0.25us/10ms -> us/s

    def _run(self, cmd: int, d: list[int], now: float, pololu: bool) -> bytes:
        entry: dict[str, typing.Any] = {'t': now, 'cmd': cmd, 'pololu': pololu}
        self.log.append(entry)
        if cmd == 0x84:
            if self._channel(d[0]):
                q = d[1] | (d[2] << 7)
                entry['targets'] = {d[0]: q / 4.0}
                self._target(d[0], q, now)
        elif cmd == 0x9F:
            if self.n_channels <= 6:
                self.errors |= PROTOCOL_ERROR   # the Micro Maestro has no such command
                return b''
            count, first = d[0], d[1]
            entry['targets'] = {}
            for i in range(count):
                ch = first + i
                if not self._channel(ch):
                    return b''
                q = d[2 + 2 * i] | (d[3 + 2 * i] << 7)
                entry['targets'][ch] = q / 4.0
                self._target(ch, q, now)
        elif cmd == 0x87:
            if self._channel(d[0]):
                self.speed[d[0]] = d[1] | (d[2] << 7)
                entry['speed'] = {d[0]: self.speed[d[0]]}
        elif cmd == 0x89:
            if self._channel(d[0]):
                self.accel[d[0]] = min(d[1] | (d[2] << 7), 255)
                entry['accel'] = {d[0]: self.accel[d[0]]}
        elif cmd == 0x90:
            if self._channel(d[0]):
                q = int(round(self._position(d[0], now) * 4))
                return bytes([q & 0xFF, q >> 8])
        elif cmd == 0x93:
            return bytes([1 if any(self._moving(c, now) for c in range(self.n_channels))
                          else 0])
        elif cmd == 0xA1:
            e, self.errors = self.errors, 0
            return bytes([e & 0xFF, e >> 8])
        elif cmd == 0xA2:
            for c in range(self.n_channels):
                self._target(c, 0, now)    # Go Home with the factory 'off' home setting
        return b''   # Mini SSC (0xFF) and 0xA4: not used by the driver

    def target_entries(self) -> list[dict[str, typing.Any]]:
        """Return the logged commands that set targets."""
        return [e for e in self.log if 'targets' in e]


# --------------------------------------------------------------------------------------
# Hiwonder LSC-16 / LSC-32 and LX-16A: frames start with 0x55 0x55


def _split_frames(buf: bytes, min_len: int, len_at: int, extra: int, shortest: int,
                  errors: list[str] | None) -> tuple[list[bytes], bytes]:
    """Return the complete 0x55 0x55 frames in buf and what is left of it."""
    frames: list[bytes] = []
    while True:
        i = buf.find(b'\x55\x55')
        if i < 0:
            return frames, (buf[-1:] if buf.endswith(b'\x55') else b'')
        if i and errors is not None:
            errors.append(f'{i} stray bytes before a header')
        buf = buf[i:]
        if len(buf) < min_len:
            return frames, buf
        length = buf[len_at]
        if length < shortest:
            if errors is not None:
                errors.append(f'bad length {length}')
            buf = buf[2:]
            continue
        if len(buf) < extra + length:
            return frames, buf
        frames.append(buf[:extra + length])
        buf = buf[extra + length:]


class LscBoard(PulseBoard):
    """An LSC board with 32 servo ports (IDs 0..31)."""

    def __init__(self, channels: int = 32, battery_mv: int = 7400,
                 **timing: typing.Any) -> None:
        """Power up: no servo has a pulse."""
        self.battery_mv = battery_mv
        super().__init__(channels, **timing)

    def _feed(self, data: bytes, now: float) -> bytes:
        frames, self._buf = _split_frames(self._buf + data, 4, 2, 2, 2, self.errors)
        return b''.join(self._frame(f[3], list(f[4:]), now) for f in frames)

    def _frame(self, cmd: int, prm: list[int], now: float) -> bytes:
        if cmd == 3:
            if len(prm) < 3 or len(prm) != 3 + 3 * prm[0]:
                self.errors.append(f'CMD_SERVO_MOVE with {len(prm)} parameter bytes')
                return b''
            count, t = prm[0], prm[1] | (prm[2] << 8)
            targets = {}
            for k in range(count):
                sid, lo, hi = prm[3 + 3 * k:6 + 3 * k]
                if sid >= self.n_channels:
                    self.errors.append(f'servo ID {sid} out of range')
                    continue
                pos = lo | (hi << 8)
                targets[sid] = pos
                track = self.servos[sid]
                if track.position(now) == 0.0:
                    track.jump(pos, now)
                else:
                    track.move(pos, now, t / 1000.0)
            self.log.append({'t': now, 'kind': 'move', 'time_ms': t, 'targets': targets})
            return b''
        if cmd == 15:
            self.log.append({'t': now, 'kind': 'battery'})
            mv = self.battery_mv
            return bytes([0x55, 0x55, 0x04, 0x0F, mv & 0xFF, mv >> 8])
        self.log.append({'t': now, 'kind': f'cmd {cmd}'})
        return b''

    def moves(self) -> list[dict[str, typing.Any]]:
        """Return the logged CMD_SERVO_MOVE frames."""
        return [e for e in self.log if e['kind'] == 'move']


def _checksum(body: typing.Iterable[int]) -> int:
    return (~sum(body)) & 0xFF


class Lx16aBoard(Board):
    """A bus of LX-16A servos with the given IDs, each starting at position start."""

    def __init__(self, ids: typing.Iterable[int] = tuple(range(16)), start: int = 500,
                 vin_mv: int = 7400, **timing: typing.Any) -> None:
        """Power up: servos unloaded, where they physically are (start)."""
        self.ids = tuple(ids)
        self.vin_mv = vin_mv
        self.errors: list[str] = []
        self.servos = {i: ServoTrack(500.0 + 2.0 * start) for i in self.ids}
        self.loaded: dict[int, bool] = {}
        super().__init__(max(self.ids, default=-1) + 1, **timing)

    def reset(self, now_s: float | None = None) -> None:
        """Power-cycle at now_s (None: time.monotonic()): motors unloaded, horns stay put."""
        if now_s is None:
            import time
            now_s = time.monotonic()
        self.loaded = dict.fromkeys(self.ids, False)
        for s in self.servos.values():
            s.jump(s.position(now_s), now_s)
        super().reset(now_s)

    def _position(self, channel: int, t: float) -> float:
        return self.servos[channel].position(t)

    def _feed(self, data: bytes, now: float) -> bytes:
        frames, self._buf = _split_frames(self._buf + data, 5, 3, 3, 3, None)
        out = b''
        for frame in frames:
            body = list(frame[2:-1])
            if _checksum(body) != frame[-1]:
                self.errors.append(f'bad checksum in {frame.hex(" ")}')
                continue
            out += self._frame(body[0], body[2], body[3:], now)
        return out

    def _reply(self, sid: int, cmd: int, params: list[int]) -> bytes:
        body = [sid, len(params) + 3, cmd] + list(params)
        return b'\x55\x55' + bytes(body + [_checksum(body)])

    def _frame(self, sid: int, cmd: int, prm: list[int], now: float) -> bytes:
        targets = self.ids if sid == 254 else ((sid,) if sid in self.ids else ())
        self.log.append({'t': now, 'id': sid, 'cmd': cmd, 'params': list(prm)})
        if cmd == 1 and len(prm) == 4:
            pos = min(max(prm[0] | (prm[1] << 8), 0), 1000)
            t = min(prm[2] | (prm[3] << 8), 30000)
            for i in targets:
                self.loaded[i] = True
                self.servos[i].move(500.0 + 2.0 * pos, now, t / 1000.0)
            self.log[-1]['target_us'] = 500.0 + 2.0 * pos
            self.log[-1]['time_ms'] = t
            return b''
        if cmd == 31 and len(prm) == 1:
            for i in targets:
                self.loaded[i] = bool(prm[0])
                if not prm[0]:
                    self.servos[i].jump(self.servos[i].position(now), now)
            return b''
        if sid == 254 or sid not in self.ids:
            return b''  # nobody answers a broadcast read or an absent ID
        if cmd == 28 and not prm:
            pos = int(round((self.servos[sid].position(now) - 500.0) / 2.0)) & 0xFFFF
            return self._reply(sid, 28, [pos & 0xFF, pos >> 8])
        if cmd == 27 and not prm:
            return self._reply(sid, 27, [self.vin_mv & 0xFF, self.vin_mv >> 8])
        return b''

    def moves(self) -> list[dict[str, typing.Any]]:
        """Return the logged SERVO_MOVE_TIME_WRITE frames."""
        return [e for e in self.log if e['cmd'] == 1]


BOARDS: dict[str, type[Board]] = {'ssc32': Ssc32Board, 'maestro': MaestroBoard,
                                  'lsc': LscBoard, 'lx16a': Lx16aBoard}
# The output pulse period of the PWM boards (the servo sees a new width once a period):
# SSC-32U user guide (20 ms frame), Maestro user's guide (the default period, 20 ms), LSC
# (50 Hz servo signal). A bus servo has no pulse.
PULSE_PERIOD_S = {'ssc32': 0.02, 'maestro': 0.02, 'lsc': 0.02, 'lx16a': None}


def make_board(protocol: str, **kwargs: typing.Any) -> Board:
    """Return a fresh board for a snake_driver protocol name (ValueError if unknown)."""
    from snake_common.validation import one_of
    one_of('protocol', protocol, tuple(BOARDS))
    return BOARDS[protocol](**kwargs)


class SimulatedBoard:
    """
    A board on a line and the servos' calibration: host bytes in, joint angle targets out.

    feed(data, now_s) -> reply bytes (the host's bytes written at now_s, the board's clock);
    joint_targets(t_s) -> the angle (rad) each joint's servo is driven to at t_s, in the
    calibration's joint order, NaN for a servo that gets no pulse (limp) or is unloaded.
    The timing is the real one: line time at baud, the board's move interpolation and its
    pulse period (snake_driver.boards.PULSE_PERIOD_S), unless given otherwise.
    """

    def __init__(self, protocol: str, calibration: Calibration, baud: int | None = None,
                 **board_kwargs: typing.Any) -> None:
        """Make the board; baud None takes the protocol's default baud rate."""
        from snake_driver.protocols import make_protocol
        proto = make_protocol(protocol)
        board_kwargs.setdefault('pulse_period_s', PULSE_PERIOD_S[protocol])
        if protocol == 'lx16a':
            board_kwargs.setdefault('ids', tuple(calibration.channels))
        self.protocol = protocol
        self.calibration = calibration
        self.board = make_board(protocol, baud=baud or proto.default_baud, **board_kwargs)
        self._channels = list(calibration.channels)

    def feed(self, data: bytes, now_s: float) -> bytes:
        """Take the host's bytes written at now_s (s); return the board's replies."""
        return self.board.feed(data, now_s)

    def pulses_us(self, t_s: float) -> list[float]:
        """Return each joint's output pulse at t_s, us (0.0: no pulse)."""
        return [self.board.pulse_us(c, t_s) for c in self._channels]

    def joint_targets(self, t_s: float) -> list[float]:
        """Return each joint's angle target at t_s, rad (NaN: not driven)."""
        out = []
        loaded = getattr(self.board, 'loaded', None)
        for j, c in zip(self.calibration.joints, self._channels):
            pw = self.board.pulse_us(c, t_s)
            if pw == 0.0 or (loaded is not None and not loaded.get(c, False)):
                out.append(math.nan)
            else:
                out.append(j.angle_rad(pw))
        return out

    def step_targets(self, t_s: float, step_s: float) -> list[float]:
        """
        Return each joint's mean angle target over [t_s, t_s + step_s], rad (NaN: not driven).

        What a servo is driven to over one physics step. A PWM board's new width starts at
        its pulse's edge, which falls between two steps: sampled at the steps instead, the
        edges would seem to come up to a step late in a pattern that repeats (every 5 pulses
        at 240 Hz), a ripple no robot has. So the step's target is the two widths weighed by
        the part of the step before and after the edge; without pulses (a bus servo) a moving
        target is linear over a step, and the mean is that of its ends.
        """
        t1 = t_s + step_s
        a = self.joint_targets(t_s)
        b = self.joint_targets(t1)
        if self.board.pulse_period_s is not None:
            edge = self.board.pulse_start_s(t1)
            before = min(max((edge - t_s) / step_s, 0.0), 1.0) if edge > t_s else 1.0
        else:
            before = 0.5
        return [before * x + (1.0 - before) * y for x, y in zip(a, b)]

    def reset(self, now_s: float) -> None:
        """Power-cycle the board at now_s (s)."""
        self.board.reset(now_s)
