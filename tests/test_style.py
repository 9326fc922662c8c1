"""The code is formatted and linted as pyproject.toml's [tool.ruff] says (ruff comes with the test extra)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("command", [["check", "--output-format", "concise"], ["format", "--check"]])
def test_ruff_is_clean(command):
    run = subprocess.run(
        [sys.executable, "-m", "ruff", *command, "."], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, (
        f"`ruff {' '.join(command)} .` (run `ruff check --fix . && ruff format .`):\n{run.stdout}{run.stderr}"
    )
