"""The benchmark's budget: what limit each run of a slot gets."""

from __future__ import annotations

import os
import sys

import pytest

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

from clock import MIN_LIMIT_S, RESERVE_FACTOR, Clock  # noqa: E402


def _clock_at(monkeypatch, seconds: float) -> Clock:
    clock = Clock({"2k": 60.0, "20k": 240.0})
    monkeypatch.setattr(clock, "elapsed", lambda: seconds)
    return clock


def test_without_runs_on_record_each_run_keeps_an_equal_share(monkeypatch):
    clock = _clock_at(monkeypatch, 60.0)             # the 20k slot just began: 240 s left
    assert clock.limit(300.0, "20k", runs_left=20) == pytest.approx(240.0 / 20)
    assert clock.limit(300.0, "20k", runs_left=1) == pytest.approx(240.0)   # the last: the rest


def test_quick_runs_on_record_leave_a_slow_run_the_time_they_do_not_need(monkeypatch):
    clock = _clock_at(monkeypatch, 120.0)            # 180 s left in the 20k slot
    for seconds in (2.0, 3.0, 2.5, 4.0, 3.0):
        clock.took("20k", seconds)
    limit = clock.limit(300.0, "20k", runs_left=18)
    assert limit == pytest.approx(180.0 - 17 * RESERVE_FACTOR * 3.0)
    assert limit > 180.0 / 18 * 4                    # well over the equal share
    clock.took("2k", 0.1)                             # another slot's runs do not count
    assert clock.limit(300.0, "20k", runs_left=18) == pytest.approx(limit)


def test_slow_runs_on_record_never_raise_the_limit_over_the_equal_share(monkeypatch):
    clock = _clock_at(monkeypatch, 120.0)
    for seconds in (40.0, 50.0, 60.0):
        clock.took("20k", seconds)
    assert clock.limit(300.0, "20k", runs_left=18) == pytest.approx(180.0 / 18)


def test_the_limit_stays_within_the_nominal_timeout_the_run_and_the_floor(monkeypatch):
    clock = _clock_at(monkeypatch, 120.0)
    clock.took("20k", 0.5)
    assert clock.limit(30.0, "20k", runs_left=2) == 30.0          # the nominal timeout
    assert _clock_at(monkeypatch, 299.0).limit(300.0, "20k", runs_left=1) == MIN_LIMIT_S
    assert Clock({"all": None}).limit(300.0, "all", runs_left=5) == 300.0   # no budget
