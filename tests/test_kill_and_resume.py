"""kill -9 at random moments, during journal repair included: resuming gives the results of an uninterrupted run."""

from __future__ import annotations

import json
import random
import subprocess
import sys
import time

import pandas as pd

from qpbench.io import save_qp
from qpbench.results import JOURNAL
from qpbench.runner import RunConfig, run

COMPARED = ["problem", "solver", "profile", "status", "certified"]
JUNK_ROWS = 200_000  # a journal of ~20 MB, so that its repair takes a while


def _rows(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[COMPARED].sort_values(COMPARED[:3]).reset_index(drop=True)


def test_kill_9_at_random_moments_then_resume_equals_an_uninterrupted_run(tmp_path, default_suite):
    problems = default_suite[:3]
    suite = tmp_path / "suite"
    for qp in problems:
        save_qp(qp, suite / qp.problem_id)
    clean = run(
        problems,
        RunConfig(("daqp", "osqp"), ("low", "mid"), repeats=1, in_process=True),
        tmp_path / "clean",
        progress=False,
    ).frame()

    out = tmp_path / "killed"
    out.mkdir()
    junk = "".join(
        json.dumps({"problem": f"other-{i}", "solver": "x", "profile": "mid"}) + "\n" for i in range(JUNK_ROWS)
    )
    (out / JOURNAL).write_text(junk + '{"problem": "half-writ')  # a run killed mid-write: repaired at the next start
    command = [
        sys.executable,
        "-m",
        "qpbench.cli",
        "run",
        "--suite",
        str(suite),
        "--solver",
        "daqp",
        "--solver",
        "osqp",
        "--profile",
        "low",
        "--profile",
        "mid",
        "--repeats",
        "1",
        "--out",
        str(out),
        "--no-progress",
    ]
    rng = random.Random(20261213)
    for attempt in range(4):
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if attempt == 0:  # during the repair: as soon as the repaired copy is being written
            deadline = time.monotonic() + 60
            while not any(out.glob(f".{JOURNAL}.*")) and time.monotonic() < deadline and process.poll() is None:
                time.sleep(0.001)
            repairing = any(out.glob(f".{JOURNAL}.*"))
        else:
            time.sleep(rng.uniform(0.3, 4.0))
        process.kill()
        process.wait()
        lines = (out / JOURNAL).read_text().splitlines()
        for line in lines[:-1]:
            json.loads(line)  # never truncated nor corrupted before its last line
        assert sum(1 for line in lines if '"other-' in line) >= JUNK_ROWS
    assert repairing  # the first kill did land during the repair
    finished = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    resumed = pd.read_parquet(out / "results.parquet")
    assert not any(out.glob(f".{JOURNAL}.*"))  # the killed repair's temporary file is cleaned up
    assert _rows(resumed).equals(_rows(clean))
