"""The type stubs match the package (mypy's stubtest), carry the native module's own
docstrings (``scripts/stub_docs.py``), and the example type-checks."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def _passes(*args: str) -> None:
    """Runs this interpreter with `args`, which must exit 0."""
    o = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=600)
    assert o.returncode == 0, o.stdout + o.stderr


@functools.cache
def _mypy_runs() -> dict[str, subprocess.Popen[str]]:
    """Both of mypy's runs, started together when the first is asked for (each takes
    one core for tens of seconds)."""
    runs = {
        "stubtest": ("-m", "mypy.stubtest", "househelper"),
        "example": ("-m", "mypy", "--strict", str(HERE / "examples" / "controller.py")),
    }
    return {
        name: subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for name, args in runs.items()
    }


def _mypy_passes(name: str) -> None:
    """Mypy's run `name` exits 0."""
    run = _mypy_runs()[name]
    out, _ = run.communicate(timeout=600)
    assert run.returncode == 0, out


def test_stubtest_finds_no_mismatch() -> None:
    _mypy_passes("stubtest")


def test_the_example_and_the_tests_type_check() -> None:
    _mypy_passes("example")


def test_the_stub_docstrings_are_the_native_modules() -> None:
    # The `///` comments of crates/py are the one place a docstring is written: `help()`
    # shows them, and `python scripts/stub_docs.py` copies them into the stub (run it
    # when this fails).
    _passes(str(HERE.parent / "scripts" / "stub_docs.py"), "--check")
