"""A per-sender rate limit on what arrives over Zenoh: a token bucket for every sender.

The inbox (zenoh_transport) bounds what is kept per key, but a sender
publishing on many topics, or as fast as its link allows, still hands the
agents' loop up to INBOX_PER_KEY messages per key in every cycle to decode
and reject. The bucket bounds that per sender, whatever the keys: at most
BURST at once and RATE a second after that. A legitimate agent stays far
below it (the fastest shipped agents tick at 500 Hz and send one or two
messages a tick and a heartbeat every 50 ms: at most about 1,020 a second;
the benchmark's EDP at 1 kHz sends its state and heartbeats, 1,020 a
second), so only a flood is cut. A
flood under a legitimate agent's name (possible only without certificates:
with TLS and access control a sender may publish only its own keys) shares
that agent's bucket, so its own messages are cut with it — which the
receiver's deadlines then see as that agent's silence.

The number of senders tracked is bounded too (MAX_SENDERS): a flood under
ever new names is refused once that many are known, as the inbox refuses
new keys.
"""

from __future__ import annotations

from dataclasses import dataclass, field

RATE = 4000.0  # messages a second per sender: about four times the fastest agent's
BURST = 32.0  # messages a sender may send at once (a loop catching up after an overrun)
MAX_SENDERS = 256  # senders tracked (the inbox's INBOX_KEYS): more are refused


@dataclass
class SenderRateLimit:
    rate: float = RATE
    burst: float = BURST
    max_senders: int = MAX_SENDERS
    refused: dict[str, int] = field(default_factory=dict)  # sender ↦ messages refused since last taken
    _buckets: dict[str, tuple[float, float]] = field(default_factory=dict)  # sender ↦ (tokens, at time)

    def __post_init__(self):
        if not (self.rate > 0 and self.burst >= 1 and self.max_senders >= 1):
            raise ValueError(
                f"rate must be > 0, burst >= 1 and max_senders >= 1 (got {self.rate}, {self.burst}, {self.max_senders})"
            )

    def allow(self, sender: str, now: float) -> bool:
        """Whether a message from `sender` arriving at `now` (s, a monotonic clock) may pass."""
        bucket = self._buckets.get(sender)
        if bucket is None:
            if len(self._buckets) >= self.max_senders:
                return self._refuse(sender)
            bucket = (self.burst, now)
        tokens, at = bucket
        tokens = min(self.burst, tokens + max(0.0, now - at) * self.rate)
        if tokens < 1.0:
            self._buckets[sender] = (tokens, now)
            return self._refuse(sender)
        self._buckets[sender] = (tokens - 1.0, now)
        return True

    def _refuse(self, sender: str) -> bool:
        if sender in self.refused or len(self.refused) < self.max_senders:
            self.refused[sender] = self.refused.get(sender, 0) + 1
        return False

    def take_refused(self) -> dict[str, int]:
        """The refusals per sender since the last call (for the run log), and start counting again."""
        refused, self.refused = self.refused, {}
        return refused
