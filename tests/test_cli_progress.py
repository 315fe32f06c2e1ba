"""Progress lines in a log (cli/progress.py): k/N with elapsed time and ETA at least every 10 s, a
heartbeat while one long step runs, and a final "done in X s".  A fake clock makes the times exact:
the ETA of k of N equal steps after t seconds is t/k·(N − k) (uniform steps)."""

from __future__ import annotations

import time

import pytest

from slabtrack.cli.progress import LogProgress, format_duration


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


@pytest.mark.parametrize(("s", "text"), [(8.25, "8.2 s"), (45.4, "45 s"), (135, "2 min 15 s"), (3720, "1 h 02 min")])
def test_format_duration(s, text):
    assert format_duration(s) == text


def test_k_of_n_elapsed_eta_every_10_s_and_done():
    lines, clock = [], Clock()
    p = LogProgress("study (4 runs)", 4, lines.append, clock=clock, heartbeat=False)
    clock.t += 5
    p.advance()  # 5 s after the start: no line yet
    assert lines == ["study (4 runs): started (4 steps)"]
    clock.t += 5
    p.advance()  # 10 s: 2 of 4 done, 5 s each → ETA 10 s
    assert lines[-1] == "study (4 runs): 2/4 (50 %), 10 s elapsed, ETA 10 s"
    clock.t += 50
    p.advance(2)
    assert lines[-1] == "study (4 runs): 4/4 (100 %), 1 min 00 s elapsed"
    p.close()
    assert lines[-1] == "study (4 runs): done in 1 min 00 s" and len(lines) == 4


def test_unknown_total_and_heartbeat_without_steps():
    lines, clock = [], Clock()
    p = LogProgress("modal basis", None, lines.append, clock=clock, heartbeat=False)
    clock.t += 12
    p.tick()  # what the heartbeat thread calls: a line although no step completed
    assert lines[-1] == "modal basis: running, 12 s elapsed"
    clock.t += 3
    p.tick()
    assert len(lines) == 2  # not again within 10 s
    p.stop()
    assert len(lines) == 2  # a failed run writes no "done"


def test_heartbeat_thread_writes_while_a_step_runs():
    lines = []
    p = LogProgress("passage", 20, lines.append, interval=0.05)
    time.sleep(0.3)
    p.close()
    beats = [line for line in lines if line.startswith("passage: 0/20")]
    assert len(beats) >= 2 and lines[-1].startswith("passage: done in")


def test_progress_bar_in_a_log(capsys):
    from slabtrack.cli.common import progress_bar, set_cli_quiet

    set_cli_quiet(False)
    with progress_bar("thickness study", 3) as advance:
        for _ in range(3):
            advance(1)
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "thickness study: started (3 steps)" and err[-1].startswith("thickness study: done in ")
