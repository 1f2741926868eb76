"""The type stubs match the package (mypy's stubtest), carry the native module's own
docstrings (``scripts/stub_docs.py``), and the example type-checks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def _passes(*args: str) -> None:
    """Runs this interpreter with `args`, which must exit 0."""
    o = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=600)
    assert o.returncode == 0, o.stdout + o.stderr


def test_stubtest_finds_no_mismatch() -> None:
    _passes("-m", "mypy.stubtest", "househelper")


def test_the_example_and_the_tests_type_check() -> None:
    _passes("-m", "mypy", "--strict", str(HERE / "examples" / "controller.py"))


def test_the_stub_docstrings_are_the_native_modules() -> None:
    # The `///` comments of crates/py are the one place a docstring is written: `help()`
    # shows them, and `python scripts/stub_docs.py` copies them into the stub (run it
    # when this fails).
    _passes(str(HERE.parent / "scripts" / "stub_docs.py"), "--check")
