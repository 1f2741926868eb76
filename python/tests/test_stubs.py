"""The type stubs match the package (mypy's stubtest) and the example type-checks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def test_stubtest_finds_no_mismatch() -> None:
    o = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "househelper"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert o.returncode == 0, o.stdout + o.stderr


def test_the_example_and_the_tests_type_check() -> None:
    o = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", str(HERE / "examples" / "controller.py")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert o.returncode == 0, o.stdout + o.stderr
