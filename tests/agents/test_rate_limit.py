"""The per-sender token bucket: what it lets through in any window, and that a sender within the
rate is never refused."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.agents.rate_limit import SenderRateLimit

RATE, BURST = 1000.0, 8.0


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(min_value=0.0, max_value=0.05), min_size=1, max_size=400))
def test_no_window_lets_through_more_than_the_burst_and_the_rate(gaps):
    limit = SenderRateLimit(rate=RATE, burst=BURST)
    times, t = [], 0.0
    for gap in gaps:
        t += gap
        times.append(t)
    passed = [at for at in times if limit.allow("s", at)]
    for i, start in enumerate(passed):  # every window that opens at a passed message
        for end in passed[i:]:
            count = sum(start <= at <= end for at in passed)
            assert count <= BURST + RATE * (end - start) + 1e-9
    assert sum(limit.take_refused().values()) == len(times) - len(passed)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(min_value=1.0 / RATE, max_value=0.05), min_size=1, max_size=400))
def test_a_sender_within_the_rate_is_never_refused(gaps):
    limit = SenderRateLimit(rate=RATE, burst=BURST)
    t = 0.0
    for gap in gaps:
        t += gap
        assert limit.allow("s", t)
    assert limit.take_refused() == {}


def test_one_senders_flood_leaves_another_sender_its_own_bucket():
    limit = SenderRateLimit(rate=RATE, burst=BURST)
    flood = sum(limit.allow("spoof", 0.0) for _ in range(1000))
    assert flood == BURST
    assert all(limit.allow("ecp1", k * 0.002) for k in range(100))
    assert limit.take_refused() == {"spoof": 1000 - BURST}
    assert limit.take_refused() == {}  # counted once, then from zero


def test_senders_past_the_cap_are_refused():
    limit = SenderRateLimit(max_senders=3)
    assert [limit.allow(f"s{i}", 0.0) for i in range(5)] == [True, True, True, False, False]
    assert limit.allow("s0", 0.0)  # the ones known keep their buckets


@pytest.mark.parametrize("kwargs", [{"rate": 0.0}, {"burst": 0.5}, {"max_senders": 0}, {"rate": float("nan")}])
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(ValueError):
        SenderRateLimit(**kwargs)
