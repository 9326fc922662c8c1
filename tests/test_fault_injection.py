"""The fault-injection script end to end (about 6 minutes on 2 cores): every case it runs is handled."""

import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.slow
def test_every_fault_case_is_handled(tmp_path):
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "fault_injection.py"
    run = subprocess.run(
        [sys.executable, str(script), "--out", str(tmp_path / "faults")], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "cases handled" in run.stdout
