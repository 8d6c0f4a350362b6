"""The PC <-> robot radio link, emulated: loss, latency and jitter (ROS-free).

AmphiBot II's PC sends gaits to the head microcontroller over a radio link and
the MCU acknowledges them (seed 000, sec. IV). The kernel here has no
``sch_netem``, so the link lives in the project: the CPG node passes every
``/gait`` message (uplink, PC -> robot) and every ``/cpg/gait_ack`` (downlink,
robot -> PC) through a :class:`RadioLink`.

Model. Each copy of a message is lost with probability ``loss``, independently
per copy and per direction; a copy that gets through arrives ``latency_s + u *
jitter_s`` later, u uniform in [0, 1). Two ways to draw the chance:

- :meth:`RadioLink.decide` (lockstep): u and the loss draw come from a hash of
  (seed, direction, message stamp, copy number, payload), not from arrival order,
  so the same run gives the same decisions whatever the wall clock and the DDS
  timing do. The copy number counts the copies of one message the receiver has
  seen (the sender resends until acknowledged). Latency is then sim time: the
  gait applies at ``stamp + delay`` instead of ``stamp``. In lockstep the sender
  holds the frame until it has the acknowledgement, so sim time cannot move while
  copies are lost and the outcome is deterministic for a seed;
- :meth:`RadioLink.draw` (realtime): a seeded ``random.Random`` per link, the
  delay a real wall-clock wait.

A lost copy is simply never seen: it is not acknowledged, and the sender's
resend is the next copy.
"""

from __future__ import annotations

import hashlib
import heapq
import math
import random
import struct
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

UPLINK = "uplink"
"""PC -> robot: the gaits (/gait)."""
DOWNLINK = "downlink"
"""Robot -> PC: the acknowledgements (/cpg/gait_ack)."""
DIRECTIONS = (UPLINK, DOWNLINK)

LATENCY_MAX_S = 10.0
"""Largest latency and jitter accepted [s]: well beyond any radio, below a protocol's window."""

_U64 = float(2**64)
REMEMBERED = 256
"""Messages whose copies the inbox counts (the copy number of the hashed draws)."""


@dataclass(frozen=True)
class Delivery:
    """What the link does with one copy: ``lost``, else it arrives ``delay_ns`` later (integer ns)."""

    lost: bool
    delay_ns: int


@dataclass(frozen=True)
class RadioLink:
    """A lossy, delaying radio link.

    Args:
        loss: probability that one copy of a message is lost, 0..1 (1: nothing gets through).
        latency_s: fixed delay of every copy that arrives, s (0..LATENCY_MAX_S).
        jitter_s: extra delay, uniform in [0, jitter_s), s (0..LATENCY_MAX_S).
        seed: seed of the drop and jitter draws (any integer).
    """

    loss: float = 0.0
    latency_s: float = 0.0
    jitter_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.loss, bool) or not (isinstance(self.loss, (int, float)) and math.isfinite(self.loss)
                                               and 0.0 <= self.loss <= 1.0):
            raise ValueError(f"loss = {self.loss!r}, allowed 0..1 (probability that a copy is lost)")
        for name in ("latency_s", "jitter_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                               and 0.0 <= value <= LATENCY_MAX_S):
                raise ValueError(f"{name} = {value!r}, allowed 0..{LATENCY_MAX_S:g} s")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ValueError(f"seed = {self.seed!r}, allowed: an integer")

    @classmethod
    def from_ms(cls, loss: float, latency_ms: float, jitter_ms: float, seed: int) -> RadioLink:
        """The link of the CPG node's parameters (``link_loss``, ``link_latency_ms``, ``link_jitter_ms``,
        ``link_seed``): latency and jitter in ms, as users give them."""
        return cls(loss=loss, latency_s=latency_ms / 1e3, jitter_s=jitter_ms / 1e3, seed=seed)

    @property
    def perfect(self) -> bool:
        """No loss, no delay: the link changes nothing."""
        return self.loss == 0.0 and self.latency_s == 0.0 and self.jitter_s == 0.0

    def _delay_ns(self, u: float) -> int:
        return round((self.latency_s + u * self.jitter_s) * 1e9)

    def decide(self, direction: str, stamp_ns: int, copy: int, payload: bytes = b"") -> Delivery:
        """The fate of copy ``copy`` (0, 1, ...) of the message stamped ``stamp_ns`` (ns), by hash.

        The same arguments give the same answer in every process and run; ``payload`` (the
        message's content) separates two messages that share a stamp.
        """
        if direction not in DIRECTIONS:
            raise ValueError(f"direction = {direction!r}, allowed: {', '.join(DIRECTIONS)}")
        if copy < 0:
            raise ValueError(f"copy = {copy!r}, allowed >= 0")
        key = struct.pack("<qqq", self.seed, int(stamp_ns), int(copy)) + direction.encode() + b"|" + payload
        digest = hashlib.blake2b(key, digest_size=16).digest()
        u_loss = int.from_bytes(digest[:8], "little") / _U64
        u_delay = int.from_bytes(digest[8:], "little") / _U64
        return Delivery(u_loss < self.loss, self._delay_ns(u_delay))

    def draw(self, rng: random.Random) -> Delivery:
        """The fate of one copy from the generator ``rng`` (realtime: arrival order decides)."""
        lost = rng.random() < self.loss
        return Delivery(lost, self._delay_ns(rng.random()))

    def describe(self) -> str:
        """One line for logs: loss in %, latency and jitter in ms."""
        return (f"loss {self.loss * 100:g} %, latency {self.latency_s * 1e3:g} ms, jitter {self.jitter_s * 1e3:g} ms, "
                f"seed {self.seed}")


def gait_key(stamp_ns: int, gait, restart: bool) -> bytes:
    """The identity of one gait message on the radio (bytes): its stamp, fields and restart flag.

    ``gait``: a :class:`lab_core.gait.GaitParams` or a GaitParameters message (the same five fields);
    the CPG node and the in-process lab hash the same bytes, so their link decides alike.
    """
    fields = (int(stamp_ns) // 1_000_000_000, int(stamp_ns) % 1_000_000_000,
              *(float(getattr(gait, f)) for f in ("frequency_hz", "amplitude_left_rad", "amplitude_right_rad",
                                                  "phase_lag_cycles", "amplitude_gain")), bool(restart))
    return repr(fields).encode()


def apply_time_ns(stamp_ns: int, clock_ns: int, delay_ns: int) -> int:
    """When a gait stamped ``stamp_ns`` that arrived ``delay_ns`` late (lockstep: sim time) applies [ns]: from its
    stamp on a link without delay, else that much after the later of its stamp and the MCU's clock ``clock_ns``."""
    return max(stamp_ns, clock_ns) + delay_ns if delay_ns else stamp_ns


@dataclass(frozen=True)
class Copy:
    """What became of one copy of a message that reached the receiving end of the link.

    ``copy``: how many copies of that message arrived before (0 for the first); ``lost``: the link
    dropped it (never seen); ``delay_ns``: its latency [ns] (lockstep: sim time to add to the apply
    time; realtime: wall time to wait before it is delivered).
    """

    copy: int
    lost: bool
    delay_ns: int


class RadioInbox:
    """The MCU's end of the radio (ROS-free): copy counting, the fate of each copy, duplicates.

    One object per MCU, used the same way by the CPG node and the in-process lab. ``lockstep``:
    fates from :meth:`RadioLink.decide` (hashed, the same whatever the arrival order), else
    from a generator seeded with the link's seed (:meth:`RadioLink.draw`). Counts go to
    :attr:`stats` (uplink_lost, downlink_lost, duplicates).
    """

    def __init__(self, link: RadioLink, lockstep: bool) -> None:
        self.link = link
        self.lockstep = lockstep
        self._rng = random.Random(link.seed)
        self._copies: OrderedDict[bytes, int] = OrderedDict()
        self._last_accepted: bytes | None = None
        self.stats = {"uplink_lost": 0, "downlink_lost": 0, "duplicates": 0}

    def _fate(self, direction: str, stamp_ns: int, copy: int, key: bytes) -> Delivery:
        if self.link.perfect:
            return Delivery(False, 0)
        return self.link.decide(direction, stamp_ns, copy, key) if self.lockstep else self.link.draw(self._rng)

    def uplink(self, key: bytes, stamp_ns: int) -> Copy:
        """A copy of the message ``key`` (its identity: stamp, fields) stamped ``stamp_ns`` [ns] arrives."""
        copy = self._copies.get(key, 0)
        self._copies[key] = copy + 1
        self._copies.move_to_end(key)
        while len(self._copies) > REMEMBERED:
            self._copies.popitem(last=False)
        fate = self._fate(UPLINK, stamp_ns, copy, key)
        if fate.lost:
            self.stats["uplink_lost"] += 1
        return Copy(copy, fate.lost, fate.delay_ns)

    def duplicate(self, key: bytes) -> bool:
        """A copy of ``key`` is delivered: True if it is a resend of the message accepted last (after a lost
        acknowledgement), to be acknowledged again and never applied again."""
        if key != self._last_accepted:
            return False
        self.stats["duplicates"] += 1
        return True

    def accepted(self, key: bytes | None) -> None:
        """The MCU took message ``key`` (None: the gait changed otherwise, e.g. by the operator's parameters,
        so the same message again is a new command)."""
        self._last_accepted = key

    def downlink(self, key: bytes, stamp_ns: int, copy: int) -> Delivery:
        """The fate of the acknowledgement of copy ``copy`` of message ``key`` on its way back."""
        fate = self._fate(DOWNLINK, stamp_ns, copy, key)
        if fate.lost:
            self.stats["downlink_lost"] += 1
        return fate


class DelayQueue:
    """Actions due at a later time [ns of a monotonic clock]: the realtime link's copies on their way."""

    def __init__(self) -> None:
        self._heap: list[tuple[int, int, Callable[[], None]]] = []
        self._seq = 0

    def push(self, due_ns: int, action: Callable[[], None]) -> None:
        self._seq += 1
        heapq.heappush(self._heap, (due_ns, self._seq, action))

    def run_due(self, now_ns: int) -> None:
        """Run, in due order, every action due at or before ``now_ns``."""
        while self._heap and self._heap[0][0] <= now_ns:
            heapq.heappop(self._heap)[2]()
