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
Servo controller protocols: pulse widths -> bytes, and replies -> values (no I/O).

Every protocol turns a list of (channel, pulse_us) targets plus a move time into the bytes
of one frame, byte-exact per the vendor's manual, and describes its queries (request bytes,
reply length, a decoder). The transport (snake_driver.link) does the I/O.

- ssc32: Lynxmotion SSC-32 / SSC-32U ASCII, one group move per frame
  `#<ch>P<pw>...T<ms><cr>`. After power-up or reset the board ignores T (and S) for a
  channel until it has had a plain `#<ch>P<pw>` (it does not know where the servo is), so
  encode_init sends plain positions. Heartbeat `Q<cr>` (reply '.' or '+'); read-back
  `QP<ch> ...<cr>` (one byte per servo, pulse / 10 us); identity `VER<cr>`.
- maestro: Pololu Maestro. Compact protocol by default; Pololu protocol (0xAA, device
  number, command & 0x7F) when a device number is given. Targets in quarter-microseconds,
  7 bits per data byte. Set Multiple Targets (0x9F, Mini Maestro 12/18/24 only) for each run
  of contiguous channels, else Set Target (0x84) per channel. No move time: the driver's
  frame rate and the per-channel Set Speed (0x87, set at init from the servo top speed)
  pace the motion. Get Errors (0xA1) is the heartbeat, Get Position (0x90) the read-back.
- lsc: Hiwonder / LewanSoul LSC-16 / LSC-32 boards, `0x55 0x55 len cmd params`;
  CMD_SERVO_MOVE (3) with a move time for all servos of the frame; CMD_GET_BATTERY_VOLTAGE
  (15, reply in mV) is the heartbeat. No read-back, no pulses-off command.
- lx16a: Hiwonder / LewanSoul LX-16A serial bus servos, `0x55 0x55 id len cmd params chk`,
  SERVO_MOVE_TIME_WRITE (1) per servo, SERVO_POS_READ (28) read-back,
  SERVO_LOAD_OR_UNLOAD_WRITE (31) to release. Half duplex: replies share the wire. Position
  0..1000 spans 240 degrees; the driver maps it to an equivalent pulse of 500 + 2 * position
  us, so calibrations stay in microseconds (about 8.33 us per degree).
"""

import dataclasses
import math
import typing

# (channel, pulse us) pairs to send; the channels of a frame
Targets = typing.Iterable[tuple[int, float]]
Channels = typing.Sequence[int]


class ProtocolError(ValueError):
    """A reply that does not match what the manual says the controller sends."""


class StaleReply(ProtocolError):
    """A well-formed reply to another, earlier query (it came after that one timed out)."""


@dataclasses.dataclass(frozen=True)
class QueryResult:
    """What one reply told us. pulses: {channel: pulse_us} read back (None: not a read-back)."""

    pulses: dict[int, float] | None = None
    controller_errors: int | None = None
    battery_mv: int | None = None
    moving: bool | None = None
    text: str | None = None


@dataclasses.dataclass(frozen=True)
class Query:
    """
    A request and how to read its reply.

    reply_len: the reply's exact length in bytes; or, when terminator is set, its largest
    length (the reply ends with terminator). decode(reply bytes) -> QueryResult, raising
    ProtocolError for a malformed reply.
    """

    request: bytes
    reply_len: int
    decode: typing.Callable[[bytes], 'QueryResult']
    terminator: bytes = b''
    what: str = ''


def line_time_s(n_bytes: int, baud: int, bits_per_byte: int = 10) -> float:
    """Return the time (s) n_bytes take on a serial line at baud (8N1: 10 bits a byte)."""
    return n_bytes * bits_per_byte / float(baud)


def max_frame_rate_hz(frame_bytes: int, baud: int, bits_per_byte: int = 10) -> float:
    """Return the highest frame rate (frames/s) a line at baud carries, frames back to back."""
    return float(baud) / (bits_per_byte * frame_bytes)


class Protocol:
    """Base class: what every protocol offers the transport. Subclasses fill it in."""

    name = ''
    channel_range: tuple[int, int] = (0, 31)
    pulse_range_us: tuple[float, float] = (500.0, 2500.0)
    resolution_us = 1.0       # the step between pulses the controller can be sent
    default_baud = 115200
    half_duplex = False
    has_readback = False
    has_release = False
    has_move_time = True
    max_move_time_ms = 65535
    # Also ask for the heartbeat when reading back (the Maestro's carries its error bits).
    heartbeat_with_readback = False
    # The read-back is the servo's own sensor (a bus servo), valid even after power-up.
    knows_position = False
    settle_tolerance_us = 0.0
    # From a frame's last byte to the board acting on it: none of the four manuals gives a
    # figure (docs/hardware.md), so 0; the actuation chain adds it to a frame's lead.
    board_latency_s = 0.0

    def quantize_us(self, pulse_us: float) -> float:
        """Return the pulse (us) the controller actually gets for a requested pulse."""
        lo, hi = self.pulse_range_us
        return float(min(max(int(round(pulse_us)), lo), hi))

    def encode_move(self, targets: Targets, move_time_ms: float | None) -> bytes:
        """Return one frame moving each (channel, pulse_us) in move_time_ms (ms)."""
        raise NotImplementedError

    def effect_bytes(self, targets: Targets, move_time_ms: float | None) -> list[int]:
        """
        Return, per target, how many bytes of its frame are in when its command acts.

        A group move (SSC-32 line, LSC frame, Maestro Set Multiple Targets) acts when its
        last byte is in, for every channel at once: the default.
        """
        targets = list(targets)
        return [len(self.encode_move(targets, move_time_ms))] * len(targets)

    def encode_init(self, targets: Targets, max_speed_us_s: typing.Sequence[float]) -> bytes:
        """
        Return the bytes that (re)initialise the controller and set targets at once.

        Sent after every (re)connect and detected reset. max_speed_us_s: per target, the
        servo's top speed (us/s), for protocols that can limit speed in the controller.
        """
        return self.encode_move(targets, 0)

    def encode_release(self, channels: Channels) -> bytes:
        """Return bytes that stop the pulses (servos go limp), or b'' if not supported."""
        return b''

    def identify(self, channels: Channels) -> Query:
        """Return the Query sent once after connecting, to check a controller answers."""
        return self.heartbeat(channels)

    def heartbeat(self, channels: Channels) -> Query:
        """Return a short Query whose reply shows the controller is alive."""
        raise NotImplementedError

    def readback(self, channels: Channels) -> list[Query]:
        """Return the Queries that read back every channel's position ([] if none)."""
        return []

    def settle_queries(self, channels: Channels) -> list[Query]:
        """
        Return the Queries that tell whether the last move has ended ([]: none can).

        Where a controller cannot tell, the link goes by the move time alone. A bus servo
        (knows_position) is asked where it is; a board is asked whether it is still moving.
        """
        return []

    def frame_bytes(self, channels: Channels, move_time_ms: float | None) -> int:
        """Return the largest frame size (bytes) for these channels and move time."""
        hi = self.pulse_range_us[1]
        return len(self.encode_move([(c, hi) for c in channels], move_time_ms))

    def clamp_time_ms(self, move_time_ms: float) -> int:
        """Return the move time as an int within what the protocol can carry."""
        return int(min(max(int(round(move_time_ms)), 0), self.max_move_time_ms))


# --------------------------------------------------------------------------------------
# Lynxmotion SSC-32 / SSC-32U


class Ssc32(Protocol):
    """Lynxmotion SSC-32 / SSC-32U (ASCII, carriage return terminated)."""

    name = 'ssc32'
    channel_range = (0, 31)
    pulse_range_us = (500.0, 2500.0)
    has_readback = True
    has_release = True

    def encode_move(self, targets: Targets, move_time_ms: float | None) -> bytes:
        """Return `#<ch>P<pw>...T<ms><cr>`; a move time of None or 0 sends plain positions."""
        parts = [f'#{int(ch)}P{int(self.quantize_us(pw))}' for ch, pw in targets]
        if move_time_ms:
            parts.append(f'T{max(1, self.clamp_time_ms(move_time_ms))}')
        return (''.join(parts) + '\r').encode('ascii')

    def encode_init(self, targets: Targets, max_speed_us_s: typing.Sequence[float]) -> bytes:
        """Return plain positions (no T): the board ignores T until it knows where servos are."""
        return self.encode_move(targets, None)

    def encode_release(self, channels: Channels) -> bytes:
        """Return `#<ch>P0...<cr>`: a pulse width of 0 stops the pulses on those channels."""
        return (''.join(f'#{int(ch)}P0' for ch in channels) + '\r').encode('ascii')

    def identify(self, channels: Channels) -> Query:
        """Return the VER query (firmware version string, ends with a carriage return)."""
        return Query(b'VER\r', 64, _decode_ver, terminator=b'\r', what='VER')

    def heartbeat(self, channels: Channels) -> Query:
        """Return `Q<cr>`: '.' when the last move is complete, '+' while it is in progress."""
        return Query(b'Q\r', 1, _decode_q, what='Q')

    def settle_queries(self, channels: Channels) -> list[Query]:
        """Return `Q<cr>`: the board says whether its group move is still under way."""
        return [self.heartbeat(channels)]

    def readback(self, channels: Channels) -> list[Query]:
        """Return one `QP<ch> QP<ch> ...<cr>` query: one byte per servo, pulse / 10 us."""
        chans = [int(c) for c in channels]
        req = (' '.join(f'QP{c}' for c in chans) + '\r').encode('ascii')

        def decode(reply: bytes) -> QueryResult:
            if len(reply) != len(chans):
                raise ProtocolError(f'QP reply has {len(reply)} bytes, expected {len(chans)}')
            bad = [b for b in reply if b and not 50 <= b <= 250]
            if bad:
                raise ProtocolError(f'QP reply {reply.hex(" ")} has {bad[0]}: a pulse / 10 us '
                                    'is 0 (no pulse) or 50 .. 250')
            return QueryResult(pulses={c: 10.0 * b for c, b in zip(chans, reply)})
        return [Query(req, len(chans), decode, what='QP')]


def _decode_q(reply: bytes) -> QueryResult:
    if reply == b'.':
        return QueryResult(moving=False)
    if reply == b'+':
        return QueryResult(moving=True)
    raise ProtocolError(f'Q reply {reply!r} is neither "." nor "+"')


def _decode_ver(reply: bytes) -> QueryResult:
    raw = reply.rstrip(b'\r\n')
    if not raw.strip() or any(not 32 <= b < 127 for b in raw) or \
            not any(chr(b).isalnum() for b in raw):
        raise ProtocolError(f'VER reply {reply!r} is not a version text (printable ASCII)')
    return QueryResult(text=raw.decode('ascii').strip())


# --------------------------------------------------------------------------------------
# Pololu Maestro

MAESTRO_SET_TARGET = 0x84
MAESTRO_SET_SPEED = 0x87
MAESTRO_SET_MULTIPLE = 0x9F
MAESTRO_GET_POSITION = 0x90
MAESTRO_GET_MOVING_STATE = 0x93
MAESTRO_GET_ERRORS = 0xA1
MAESTRO_ERROR_BITS = ('serial signal', 'serial overrun', 'serial RX buffer full',
                      'serial CRC', 'serial protocol', 'serial timeout', 'script stack',
                      'script call stack', 'script program counter')


def maestro_error_text(bits: int) -> str:
    """Return the Maestro error register as text, e.g. 'serial protocol, serial timeout'."""
    names = [n for i, n in enumerate(MAESTRO_ERROR_BITS) if bits & (1 << i)]
    return ', '.join(names) if names else 'none'


def _seven_bit_pair(value: int) -> list[int]:
    return [value & 0x7F, (value >> 7) & 0x7F]


class Maestro(Protocol):
    """Pololu Maestro: compact protocol, or the Pololu protocol with a device number."""

    name = 'maestro'
    channel_range = (0, 23)
    pulse_range_us = (64.0, 4095.75)  # the 14-bit target, in us; the board clamps further
    resolution_us = 0.25
    has_readback = True
    has_release = True
    has_move_time = False
    heartbeat_with_readback = True

    def __init__(self, device_number: int | None = None, set_multiple: bool = True) -> None:
        """device_number: None for the compact protocol, 0..127 for the Pololu protocol."""
        if device_number is not None and not 0 <= int(device_number) <= 127:
            raise ValueError(f'maestro.device_number = {device_number!r} is not allowed: it '
                             'must be in [0, 127], or -1 for the compact protocol')
        self.device_number = None if device_number is None else int(device_number)
        self.set_multiple = bool(set_multiple)

    def quantize_us(self, pulse_us: float) -> float:
        """Return the pulse the Maestro gets: a whole number of quarter-microseconds."""
        lo, hi = self.pulse_range_us
        return min(max(round(pulse_us * 4.0), int(lo * 4)), int(hi * 4)) / 4.0

    def _cmd(self, command: int, data: list[int]) -> list[int]:
        if self.device_number is None:
            return [command] + data
        return [0xAA, self.device_number, command & 0x7F] + data

    def _targets(self, targets: Targets) -> bytes:
        return self._targets_q([(int(ch), int(round(self.quantize_us(pw) * 4)))
                                for ch, pw in targets])

    def _targets_q(self, items: list[tuple[int, int]]) -> bytes:
        """Encode (channel, target in quarter-us) pairs."""
        out: list[int] = []
        if not self.set_multiple:
            for channel, quarters in items:
                out += self._cmd(MAESTRO_SET_TARGET, [channel] + _seven_bit_pair(quarters))
            return bytes(out)
        run: list[tuple[int, int]] = []
        pairs: list[tuple[int | None, int | None]] = [*sorted(items), (None, None)]
        for ch, q in pairs:
            if run and (ch is None or ch != run[-1][0] + 1):
                if len(run) == 1:  # Set Target is a byte shorter for a lone channel
                    out += self._cmd(MAESTRO_SET_TARGET, [run[0][0]] + _seven_bit_pair(run[0][1]))
                else:
                    data = [len(run), run[0][0]]
                    for _c, v in run:
                        data += _seven_bit_pair(v)
                    out += self._cmd(MAESTRO_SET_MULTIPLE, data)
                run = []
            if ch is not None and q is not None:
                run.append((ch, q))
        return bytes(out)

    def encode_move(self, targets: Targets, move_time_ms: float | None) -> bytes:
        """
        Return Set Multiple Targets per contiguous run (or Set Target per channel).

        The Maestro has no move time: move_time_ms is ignored.
        """
        return self._targets(targets)

    def effect_bytes(self, targets: Targets, move_time_ms: float | None) -> list[int]:
        """Return the bytes in when each target acts: a Set Target acts on its own."""
        if self.set_multiple:
            return super().effect_bytes(targets, move_time_ms)
        out, n = [], 0
        for t in targets:
            n += len(self._targets([t]))
            out.append(n)
        return out

    def encode_init(self, targets: Targets, max_speed_us_s: typing.Sequence[float]) -> bytes:
        """Return Set Speed per channel (units of 0.25 us / 10 ms), then the targets."""
        targets = list(targets)
        out: list[int] = []
        for (ch, _pw), speed in zip(targets, max_speed_us_s):
            units = 0 if not speed or math.isinf(speed) else \
                min(max(int(round(speed * 4.0 / 100.0)), 1), 0x3FFF)
            out += self._cmd(MAESTRO_SET_SPEED, [int(ch)] + _seven_bit_pair(units))
        return bytes(out) + self._targets(targets)

    def encode_release(self, channels: Channels) -> bytes:
        """Return a target of 0 for every channel: 0 tells the Maestro to stop the pulses."""
        return self._targets_q([(int(c), 0) for c in channels])

    def heartbeat(self, channels: Channels) -> Query:
        """Return Get Errors: two bytes, error bits 0-7 then 8-15 (reading clears them)."""
        def decode(reply: bytes) -> QueryResult:
            if len(reply) != 2:
                raise ProtocolError(f'Get Errors reply has {len(reply)} bytes, expected 2')
            if reply[1] >> (len(MAESTRO_ERROR_BITS) - 8):
                raise ProtocolError(f'Get Errors reply {reply.hex(" ")} sets error bits the '
                                    'Maestro does not have')
            return QueryResult(controller_errors=reply[0] | (reply[1] << 8))
        return Query(bytes(self._cmd(MAESTRO_GET_ERRORS, [])), 2, decode, what='Get Errors')

    def settle_queries(self, channels: Channels) -> list[Query]:
        """Return Get Moving State: 1 while any output is still on its way to its target."""
        def decode(reply: bytes) -> QueryResult:
            if len(reply) != 1 or reply[0] > 1:
                raise ProtocolError(f'Get Moving State reply {reply.hex(" ")} is not one '
                                    'byte 00 or 01')
            return QueryResult(moving=bool(reply[0]))
        return [Query(bytes(self._cmd(MAESTRO_GET_MOVING_STATE, [])), 1, decode,
                      what='Get Moving State')]

    def readback(self, channels: Channels) -> list[Query]:
        """
        Return one query of Get Position for every channel: two bytes each, little-endian.

        The position is in quarter-microseconds; 0 means the channel sends no pulses.
        """
        chans = [int(c) for c in channels]
        req = b''.join(bytes(self._cmd(MAESTRO_GET_POSITION, [c])) for c in chans)

        def decode(reply: bytes) -> QueryResult:
            if len(reply) != 2 * len(chans):
                raise ProtocolError(f'Get Position replies have {len(reply)} bytes, expected '
                                    f'{2 * len(chans)}')
            quarters = [reply[2 * i] | (reply[2 * i + 1] << 8) for i in range(len(chans))]
            bad = [q for q in quarters if q and not 4 * 64 <= q <= 4 * 4095.75]
            if bad:
                raise ProtocolError(f'Get Position reply has {bad[0]} quarter-us: a position '
                                    'is 0 (no pulses) or 256 .. 16383')
            return QueryResult(pulses={c: q / 4.0 for c, q in zip(chans, quarters)})
        return [Query(req, 2 * len(chans), decode, what='Get Position')]


# --------------------------------------------------------------------------------------
# Hiwonder / LewanSoul LSC-16 / LSC-32

LSC_HEADER = b'\x55\x55'
LSC_CMD_SERVO_MOVE = 3
LSC_CMD_GET_BATTERY_VOLTAGE = 15


class Lsc(Protocol):
    """Hiwonder / LewanSoul LSC series servo controller boards."""

    name = 'lsc'
    channel_range = (0, 31)
    pulse_range_us = (500.0, 2500.0)
    default_baud = 9600

    def encode_move(self, targets: Targets, move_time_ms: float | None) -> bytes:
        """
        Return CMD_SERVO_MOVE: count, time (lo, hi), then (id, pos lo, pos hi) per servo.

        Length = 3 * count + 5. All servos of the frame arrive in move_time_ms.
        """
        targets = list(targets)
        if not 1 <= len(targets) <= 32:
            raise ValueError(f'CMD_SERVO_MOVE takes 1 .. 32 servos, not {len(targets)}')
        t = self.clamp_time_ms(move_time_ms or 0)
        data = [len(targets), t & 0xFF, t >> 8]
        for ch, pw in targets:
            p = int(self.quantize_us(pw))
            data += [int(ch), p & 0xFF, p >> 8]
        return LSC_HEADER + bytes([len(data) + 2, LSC_CMD_SERVO_MOVE] + data)

    def heartbeat(self, channels: Channels) -> Query:
        """Return CMD_GET_BATTERY_VOLTAGE; the reply is 0x55 0x55 0x04 0x0F mV-lo mV-hi."""
        def decode(reply: bytes) -> QueryResult:
            if len(reply) != 6 or reply[:4] != LSC_HEADER + bytes([4,
                                                                   LSC_CMD_GET_BATTERY_VOLTAGE]):
                raise ProtocolError(f'battery voltage reply {reply.hex(" ")} is not '
                                    '55 55 04 0f lo hi')
            return QueryResult(battery_mv=reply[4] | (reply[5] << 8))
        return Query(LSC_HEADER + bytes([2, LSC_CMD_GET_BATTERY_VOLTAGE]), 6, decode,
                     what='CMD_GET_BATTERY_VOLTAGE')


# --------------------------------------------------------------------------------------
# Hiwonder / LewanSoul LX-16A serial bus servos

LX_MOVE_TIME_WRITE = 1
LX_VIN_READ = 27
LX_POS_READ = 28
LX_LOAD_OR_UNLOAD_WRITE = 31


def lx16a_checksum(body: typing.Iterable[int]) -> int:
    """Return ~(ID + Length + Cmd + params) & 0xFF for body = [id, length, cmd, params...]."""
    return (~sum(body)) & 0xFF


def lx16a_frame(servo_id: int, cmd: int, params: typing.Sequence[int] = ()) -> bytes:
    """Return one bus servo frame: 0x55 0x55 id len cmd params checksum (len = N + 3)."""
    body = [servo_id, len(params) + 3, cmd] + list(params)
    return LSC_HEADER + bytes(body + [lx16a_checksum(body)])


def lx16a_parse_reply(reply: bytes, servo_id: int, cmd: int) -> bytes:
    """Return the parameter bytes of a reply frame, or raise ProtocolError."""
    if len(reply) < 6 or reply[:2] != LSC_HEADER:
        raise ProtocolError(f'bus servo reply {reply.hex(" ")} does not start with 55 55')
    body = list(reply[2:-1])
    if lx16a_checksum(body) != reply[-1]:
        raise ProtocolError(f'bus servo reply {reply.hex(" ")} has a bad checksum')
    if body[1] != len(reply) - 3:
        raise ProtocolError(f'bus servo reply {reply.hex(" ")} has length byte {body[1]} '
                            f'for {len(reply) - 3} bytes')
    if body[0] != servo_id or body[2] != cmd:
        # A servo that answered late (after its query timed out): not garbage, just old.
        raise StaleReply(f'bus servo reply {reply.hex(" ")} is not a reply of servo '
                         f'{servo_id} to command {cmd}')
    return bytes(body[3:])


class Lx16a(Protocol):
    """Hiwonder / LewanSoul LX-16A bus servos (channel = servo ID)."""

    name = 'lx16a'
    channel_range = (0, 253)
    pulse_range_us = (500.0, 2500.0)
    resolution_us = 2.0
    half_duplex = True
    has_readback = True
    has_release = True
    knows_position = True
    max_move_time_ms = 30000
    # A servo at rest reads within this of where it was sent (its own deadband and sensor
    # step; 4 position units, about 1 deg): then its move has ended.
    settle_tolerance_us = 8.0

    @staticmethod
    def position_of(pulse_us: float) -> int:
        """Return the servo position (0..1000) for an equivalent pulse (us)."""
        return min(max(int(round((pulse_us - 500.0) / 2.0)), 0), 1000)

    @staticmethod
    def pulse_of(position: int) -> float:
        """Return the equivalent pulse (us) of a servo position."""
        return 500.0 + 2.0 * position

    def quantize_us(self, pulse_us: float) -> float:
        """Return the equivalent pulse the servo gets: positions step by 2 us."""
        return self.pulse_of(self.position_of(pulse_us))

    def encode_move(self, targets: Targets, move_time_ms: float | None) -> bytes:
        """Return SERVO_MOVE_TIME_WRITE per servo: position lo, hi, time lo, hi."""
        t = self.clamp_time_ms(move_time_ms or 0)
        out = b''
        for ch, pw in targets:
            p = self.position_of(pw)
            out += lx16a_frame(int(ch), LX_MOVE_TIME_WRITE, [p & 0xFF, p >> 8, t & 0xFF, t >> 8])
        return out

    def effect_bytes(self, targets: Targets, move_time_ms: float | None) -> list[int]:
        """Return the bytes in when each servo acts: its own packet, one after the other."""
        out, n = [], 0
        for t in targets:
            n += len(self.encode_move([t], move_time_ms))
            out.append(n)
        return out

    def encode_release(self, channels: Channels) -> bytes:
        """Return SERVO_LOAD_OR_UNLOAD_WRITE 0 per servo: motor off, the servo goes limp."""
        return b''.join(lx16a_frame(int(c), LX_LOAD_OR_UNLOAD_WRITE, [0]) for c in channels)

    def heartbeat(self, channels: Channels) -> Query:
        """Return SERVO_VIN_READ of the first servo (reply: voltage in mV)."""
        sid = int(channels[0])

        def decode(reply: bytes) -> QueryResult:
            p = lx16a_parse_reply(reply, sid, LX_VIN_READ)
            return QueryResult(battery_mv=p[0] | (p[1] << 8))
        return Query(lx16a_frame(sid, LX_VIN_READ), 8, decode, what='SERVO_VIN_READ')

    def identify(self, channels: Channels) -> Query:
        """Return the position read of the first servo."""
        return self.readback(channels[:1])[0]

    def settle_queries(self, channels: Channels) -> list[Query]:
        """Return the position reads: a bus servo has ended its move when it reads there."""
        return self.readback(channels)

    def readback(self, channels: Channels) -> list[Query]:
        """Return one SERVO_POS_READ query per servo (half duplex: one at a time)."""
        out = []
        for c in channels:
            sid = int(c)

            def decode(reply: bytes, sid: int = sid) -> QueryResult:
                p = lx16a_parse_reply(reply, sid, LX_POS_READ)
                pos = p[0] | (p[1] << 8)
                if pos >= 0x8000:
                    pos -= 0x10000
                return QueryResult(pulses={sid: self.pulse_of(pos)})
            out.append(Query(lx16a_frame(sid, LX_POS_READ), 8, decode, what='SERVO_POS_READ'))
        return out


PROTOCOLS = ('ssc32', 'maestro', 'lsc', 'lx16a')


def make_protocol(name: str, maestro_device_number: int | None = -1,
                  maestro_set_multiple: bool = True) -> Protocol:
    """Return the Protocol called name; raises ValueError naming `protocol` otherwise."""
    from snake_common.validation import one_of
    one_of('protocol', name, PROTOCOLS)
    if name == 'ssc32':
        return Ssc32()
    if name == 'maestro':
        dev = None if maestro_device_number is None or maestro_device_number < 0 \
            else maestro_device_number
        return Maestro(dev, maestro_set_multiple)
    if name == 'lsc':
        return Lsc()
    return Lx16a()
