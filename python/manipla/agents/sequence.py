"""Which sequence numbers a receiver still accepts: per sender, topic and session.

A sender's numbers only grow within one session (one run of its process),
so within a session a number not above the last accepted one is stale — a
replay, or a duplicate. A new session starts afresh: a restarted agent
counts from 1 again and is accepted at once, never locked out by what its
former self sent. Nor can a session that is not the sender's lock it out:
a forged session with a number near 2^63 is kept apart from the genuine
one. (Whether a session may speak for a sender at all is the transport's
to check: under mutual TLS only the sender's own group can put under its
name; see access.)

The last SESSIONS_KEPT sessions per sender and topic are remembered, the
least recently heard of forgotten first, so memory stays bounded whatever
a sender claims; a session forgotten and heard of again starts afresh.
"""

from __future__ import annotations

SESSIONS_KEPT = 4


class Sequences:
    def __init__(self) -> None:
        self._last: dict[tuple[str, str], dict[int, int]] = {}  # (sender, topic) ↦ session ↦ last number

    def fresh(self, sender: str, topic: str, session: int, seq: int) -> bool:
        """Whether `seq` is above the last accepted from this sender's session on this topic."""
        return seq > self._last.get((sender, topic), {}).get(session, -1)

    def accept(self, sender: str, topic: str, session: int, seq: int) -> None:
        sessions = self._last.setdefault((sender, topic), {})
        sessions.pop(session, None)
        sessions[session] = seq  # the most recently heard of last
        if len(sessions) > SESSIONS_KEPT:
            del sessions[next(iter(sessions))]

    def latest(self) -> dict[tuple[str, str], int]:
        """(sender, topic) ↦ the last number accepted, from the session heard of most recently."""
        return {key: next(reversed(sessions.values())) for key, sessions in self._last.items()}
