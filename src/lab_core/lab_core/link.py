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
import math
import random
import struct
from dataclasses import dataclass

UPLINK = "uplink"
"""PC -> robot: the gaits (/gait)."""
DOWNLINK = "downlink"
"""Robot -> PC: the acknowledgements (/cpg/gait_ack)."""
DIRECTIONS = (UPLINK, DOWNLINK)

LATENCY_MAX_S = 10.0
"""Largest latency and jitter accepted [s]: well beyond any radio, below a protocol's window."""

_U64 = float(2**64)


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
