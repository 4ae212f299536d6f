"""A flood over Zenoh stays bounded in the receiver: the newest messages per key, a cap on keys."""

import time

from manipla.agents.launcher import free_port
from manipla.agents.rate_limit import BURST, SenderRateLimit
from manipla.agents.zenoh_transport import INBOX_KEYS, INBOX_PER_KEY, ZenohTransport, session_config


def _pair(rate_limit=lambda: SenderRateLimit(rate=1e9, burst=1e9)):
    """A receiver (by default without a rate limit to speak of, so that the inbox's own bounds show)
    and a sender connected to it."""
    port = free_port()
    receiver = ZenohTransport(session_config(listen=[f"tcp/127.0.0.1:{port}"]), rate_limit=rate_limit)
    sender = ZenohTransport(session_config(connect=[f"tcp/127.0.0.1:{port}"]))
    return receiver, sender


def _wait_until(condition, seconds: float = 10.0) -> None:
    deadline = time.time() + seconds
    while not condition() and time.time() < deadline:
        time.sleep(0.05)


def _connected(receiver, sender, topic: str, got: list) -> None:
    """Probe until a message gets through, then let the probes still in flight arrive and go."""
    _wait_until(lambda: (sender.publish(topic, b"probe", "probe"), receiver.deliver())[1] > 0)
    time.sleep(0.5)
    receiver.deliver()
    got.clear()


def test_a_flood_on_one_topic_keeps_only_the_newest_and_counts_the_rest():
    receiver, sender = _pair()
    got: list[bytes] = []
    receiver.subscribe("edp1/target", lambda data, origin: got.append(data))
    try:
        _connected(receiver, sender, "edp1/target", got)
        flood = 5000
        for i in range(flood):
            sender.publish("edp1/target", i.to_bytes(4, "big"), "ecp1")
        _wait_until(lambda: receiver.dropped >= flood - INBOX_PER_KEY)
        assert receiver.deliver() == INBOX_PER_KEY and len(got) == INBOX_PER_KEY
        assert [int.from_bytes(g, "big") for g in got] == list(range(flood - INBOX_PER_KEY, flood))  # the newest
        assert receiver.dropped == flood - INBOX_PER_KEY  # the rest counted
        sender.publish("edp1/target", b"after", "ecp1")
        _wait_until(lambda: receiver.deliver() > 0)
        assert got[-1] == b"after"  # and it still takes messages
    finally:
        sender.close()
        receiver.close()


def test_a_flood_of_new_keys_under_a_wildcard_is_capped():
    receiver, sender = _pair()
    got: list[bytes] = []
    receiver.subscribe("heartbeat/*", lambda data, origin: got.append(data))
    try:
        keys = INBOX_KEYS + 100
        _connected(receiver, sender, "heartbeat/probe", got)
        for i in range(keys):
            sender.publish(f"heartbeat/spoof{i}", b"x", "spoof")
        _wait_until(lambda: receiver.dropped >= keys - INBOX_KEYS)
        assert receiver.deliver() == INBOX_KEYS and receiver.dropped == keys - INBOX_KEYS
    finally:
        sender.close()
        receiver.close()


RATE_IN_TEST = 500.0  # messages a second


def _settled(receiver, seconds: float = 10.0) -> float:
    """Wait until the receiver's drop count has not changed for 0.3 s (every message arrived);
    the time it last changed."""
    last, changed, deadline = -1, time.monotonic(), time.monotonic() + seconds
    while time.monotonic() < deadline and time.monotonic() - changed < 0.3:
        if receiver.dropped != last:
            last, changed = receiver.dropped, time.monotonic()
        time.sleep(0.01)
    return changed


def test_a_flood_from_one_sender_on_many_topics_is_cut_to_the_rate_limit_and_others_still_get_through():
    # a rate far below what Zenoh hands this process a second (several thousand, on a loaded machine),
    # so the flood is cut however fast the machine is
    receiver, sender = _pair(rate_limit=lambda: SenderRateLimit(rate=RATE_IN_TEST, burst=BURST))
    got: list[tuple[bytes, str]] = []
    receiver.subscribe("edp1/*", lambda data, origin: got.append((data, origin)))
    try:
        _connected(receiver, sender, "edp1/probe", got)
        receiver.refused()
        flood, topics = 5000, 20
        started = time.monotonic()
        for i in range(flood):
            sender.publish(f"edp1/t{i % topics}", b"x", "spoof")
        arrived = _settled(receiver) - started
        refused = receiver.refused()
        passed = flood - refused.get("spoof", 0)
        assert passed <= BURST + RATE_IN_TEST * arrived  # the bucket's bound over the flood's arrival
        assert refused["spoof"] > flood / 2 and set(refused) == {"spoof"}
        receiver.deliver()
        got.clear()
        sender.publish("edp1/target", b"genuine", "ecp1")  # another sender has a bucket of its own
        _wait_until(lambda: receiver.deliver() > 0)
        assert got == [(b"genuine", "ecp1")]
    finally:
        sender.close()
        receiver.close()


class Flooded:
    """A transport whose inbox has just let 40 messages go, 30 of them refused by the rate limit."""

    dropped = 40

    def refused(self) -> dict[str, int]:
        return {"spoof": 30}

    def deliver(self) -> int:
        return 0

    def subscribe(self, pattern, handler) -> None:
        pass


def test_the_loop_logs_what_a_full_inbox_dropped_once_a_second():
    from manipla.agents.realtime import RealtimeRunner
    from manipla.agents.runlog import RunLog

    log = RunLog()
    runner = RealtimeRunner([], Flooded(), cycle=0.002, log=log)
    runner.run(0.05)
    entries = [e for e in log.entries if e["kind"] == "dropped"]
    assert len(entries) == 1 and entries[0]["messages"] == 40 and entries[0]["total"] == 40
    assert entries[0]["rate_limited"] == {"spoof": 30}
