"""`gaitstudio synthesize` as a user runs it (cli_synthesize.py)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from gaitstudio.gait.files import load_gait


def _synthesize(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gaitstudio", "synthesize", *args],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def test_writes_a_valid_gait_and_reports_it(tmp_path: Path) -> None:
    out = tmp_path / "g.yaml"
    proc = _synthesize("--failed", "6", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    assert set(got) >= {"gait", "file", "min_margin_m", "speed_mps", "period_s", "candidates",
                        "seconds"}  # fmt: skip
    assert got["file"] == str(out) and got["gait"] == "without-6"
    gait = load_gait(out)
    assert gait.name == "without-6" and gait.period_s == got["period_s"]
    assert "leg" in gait.description and got["min_margin_m"] >= 0.03
    valid = subprocess.run(
        [sys.executable, "-m", "gaitstudio", "validate", str(out)], capture_output=True
    )
    assert valid.returncode == 0
    again = _synthesize("--failed", "6", "--out", str(out))
    assert again.returncode == 1 and "exists" in again.stderr  # nothing is overwritten
    assert load_gait(out).keyframes.tobytes() == gait.keyframes.tobytes()


def test_no_stable_gait_exits_1_and_writes_nothing(tmp_path: Path, four_legged_robot: Path) -> None:
    out = tmp_path / "none.yaml"
    proc = _synthesize("--failed", "1", "--failed", "3", "--out", str(out), "--json")
    assert proc.returncode == 1
    assert json.loads(proc.stdout)["gait"] is None
    assert "no swing order" in proc.stderr and not out.exists()
    quad = four_legged_robot
    proc = _synthesize("--robot", str(quad), "--failed", "1", "--out", str(out))
    assert proc.returncode == 1 and "at least 4" in proc.stderr and not out.exists()
    bad = _synthesize("--failed", "9", "--out", str(out))
    assert bad.returncode == 1 and "distinct names of robot 'daisy'" in bad.stderr
