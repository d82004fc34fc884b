"""Ctrl-C and SIGTERM stop a command with exit status 130, its partial results written with
status "interrupted", and no study writes verdicts from an interrupted run."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from passive_arm.engine.master import RunInterrupted, run
from passive_arm.engine.scenario import load_scenario

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")]

# Long enough (about 30 s) never to finish before the signal.
LONG = ["--set", "experiment.stop_time=600", "--set", "events.0.time=1",
        "--set", "experiment.record_interval=0.01"]


def _command(fmu_dir, out, *command):
    return subprocess.Popen([sys.executable, "-m", "passive_arm", *command, "--fmu-dir",
                             str(fmu_dir), "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _interrupt(process, signals, after=3.0):
    time.sleep(after)
    for signum in signals:
        process.send_signal(signum)
        time.sleep(0.05)
    out, err = process.communicate(timeout=60)
    return process.returncode, err


@pytest.mark.parametrize("signals", [[signal.SIGINT], [signal.SIGTERM],
                                     [signal.SIGINT, signal.SIGINT]],
                         ids=["ctrl-c", "sigterm", "ctrl-c twice"])
def test_run_is_interrupted_and_writes_its_partial_results(fmu_dir, tmp_path, signals):
    out = tmp_path / "run"
    code, err = _interrupt(_command(fmu_dir, out, "run", "paper_afsc", *LONG), signals)
    assert code == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and str(out) in lines[0], err
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "interrupted"
    assert "interrupted by SIG" in record["error"]
    assert 0.0 < record["end_time_s"] < 600.0 and record["samples"] > 1
    assert json.loads((out / "metrics.json").read_text())["status"] == "interrupted"


def test_an_interrupted_paper_study_writes_no_verdicts(fmu_dir, tmp_path):
    out = tmp_path / "paper"
    code, err = _interrupt(_command(fmu_dir, out, "paper", *LONG), [signal.SIGINT])
    assert code == 130, err
    assert not (out / "report.md").exists() and not (out / "claims.json").exists()
    interrupted = [json.loads(p.read_text())["status"] for p in out.glob("*/run.json")]
    assert interrupted == ["interrupted"]


def test_the_api_raises_keyboard_interrupt_after_cleanup(fmu_dir):
    scenario = load_scenario("paper_afsc", ["experiment.stop_time=600", "events.0.time=1",
                                            "experiment.record_interval=0.01"])
    timer = threading.Timer(1.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(RunInterrupted) as raised:
        run(scenario, fmu_dir, build=False)
    timer.join()
    assert isinstance(raised.value, KeyboardInterrupt)
    result = raised.value.result
    assert result.status == "interrupted" and 0.0 < result.end_time_s < 600.0
    # The handlers are back: the process's own Ctrl-C handling is untouched.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
