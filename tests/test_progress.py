"""Progress lines: live on a terminal, a plain line every few seconds in a log, with count,
rate and the time still to go."""

import io

import pytest

from workbench import progress as progress_module
from workbench.progress import Progress


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(progress_module.time, "perf_counter", clock)
    return clock


def _stderr(monkeypatch, tty: bool) -> io.StringIO:
    stream = io.StringIO()
    stream.isatty = lambda: tty
    monkeypatch.setattr(progress_module.sys, "stderr", stream)
    return stream


def test_a_log_gets_a_line_every_interval_with_rate_and_eta(monkeypatch, clock):
    err = _stderr(monkeypatch, tty=False)
    bar = Progress("study x", total=10, unit="cases", log_interval=10.0)
    for done in range(1, 11):
        clock.now += 4.0  # one case every 4 s: 0.25 cases/s
        bar.update(done)
    bar.close()
    lines = err.getvalue().splitlines()
    # Lines at 12, 24 and 36 s (every 10 s at the earliest), and one at the end (40 s).
    assert len(lines) == 4 and "\r" not in err.getvalue()
    assert lines[0] == "study x   30.0%  3/10 cases  0.25 cases/s  ETA 28 s  [elapsed 12 s]"
    assert lines[-1].startswith("study x  100.0%  10/10 cases") and "ETA 0 s" in lines[-1]


def test_a_short_job_stays_silent_in_a_log(monkeypatch, clock):
    err = _stderr(monkeypatch, tty=False)
    bar = Progress("quick", total=3, unit="cases")
    for done in (1, 2, 3):
        clock.now += 1.0
        bar.update(done)
    bar.close()
    assert err.getvalue() == ""


def test_a_terminal_gets_one_live_line(monkeypatch, clock):
    err = _stderr(monkeypatch, tty=True)
    bar = Progress("run", total=2.0, unit="s")
    for done in (0.5, 1.0, 2.0):
        clock.now += 90.0
        bar.update(done)
    bar.close()
    text = err.getvalue()
    assert text.count("\r") == 3 and text.endswith("\n") and text.count("\n") == 1
    # 0.5 of 2 s simulated in 90 s: the other 1.5 s take 270 s.
    assert "ETA 4 min 30 s  [elapsed 1 min 30 s]" in text.split("\r")[1]
    assert "[elapsed 4 min 30 s]" in text.split("\r")[3]


def test_disabled_is_silent(monkeypatch, clock):
    err = _stderr(monkeypatch, tty=True)
    bar = Progress("run", total=1.0, enabled=False)
    bar.update(1.0)
    bar.close()
    assert err.getvalue() == ""
