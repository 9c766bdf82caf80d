"""The benchmark's timers: how many calls they make, and in what order."""

import time

from polypus.bench import _best_time, _best_times_interleaved


def test_best_time_gives_a_short_call_more_tries_up_to_a_limit():
    calls = []
    fn = lambda: calls.append(time.perf_counter())  # noqa: E731
    assert _best_time(fn, 3) >= 0 and len(calls) == 3
    calls.clear()
    t0 = time.perf_counter()
    _best_time(lambda: (calls.append(0), time.sleep(0.002)), 3, at_least_s=0.02)
    assert len(calls) > 3 and time.perf_counter() - t0 >= 0.02  # calls until 0.02 s are spent
    calls.clear()
    _best_time(fn, 3, at_least_s=10.0, most=40)
    assert len(calls) == 40


def test_interleaved_timing_calls_each_in_turn_and_keeps_each_best():
    order = []
    fns = {"slow": lambda: (order.append("slow"), time.sleep(0.003)), "fast": lambda: order.append("fast")}
    best = _best_times_interleaved(fns, 4)
    assert order == ["slow", "fast"] * 5  # one warm-up round, then four timed
    assert best["slow"] >= 0.003 > best["fast"] >= 0
