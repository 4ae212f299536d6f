"""A flood over Zenoh stays bounded in the receiver: the newest messages per key, a cap on keys."""

import time

from manipla.agents.launcher import free_port
from manipla.agents.zenoh_transport import INBOX_KEYS, INBOX_PER_KEY, ZenohTransport, session_config


def _pair():
    port = free_port()
    receiver = ZenohTransport(session_config(listen=[f"tcp/127.0.0.1:{port}"]))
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
        assert receiver.dropped == flood - INBOX_PER_KEY                                           # the rest counted
        sender.publish("edp1/target", b"after", "ecp1")
        _wait_until(lambda: receiver.deliver() > 0)
        assert got[-1] == b"after"                                                 # and it still takes messages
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


class Flooded:
    """A transport whose inbox has just let 40 messages go."""

    dropped = 40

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
