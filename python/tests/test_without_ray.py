"""Without the ``ray`` extra, ``distributed`` and ``sweep`` name the extra that is
missing (``RayExtraError``, a ``ModuleNotFoundError``) rather than Ray's module; the
rest of the package needs no Ray. Ray is hidden from this process for each test."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import househelper as hh
from househelper import distributed
from househelper.sweep import main as sweep_main


@pytest.fixture
def no_ray_installed(monkeypatch: pytest.MonkeyPatch) -> None:
    """``import ray`` (and any of its modules) fails as if Ray were not installed."""
    for name in [n for n in sys.modules if n == "ray" or n.startswith("ray.")] + ["ray"]:
        monkeypatch.setitem(sys.modules, name, None)


def test_the_missing_extra_is_named(no_ray_installed: None, tmp_path: Path) -> None:
    extra = r'needs Ray.*not installed \(no module named `ray.*`\).* pip install "househelper\[ray\]"'
    with pytest.raises(hh.RayExtraError, match=extra):
        distributed.train(1000, out=tmp_path / "p.sqlite")
    with pytest.raises(ModuleNotFoundError, match=extra):
        with distributed.ray_session():
            pass
    with pytest.raises(hh.RayExtraError, match=r'sweep\(\) needs Ray Tune.* pip install "househelper\[ray\]".*"\./python\[ray\]"'):
        hh.sweep({"alpha": 0.5}, 1000)
    # Before any other check: a house given as a path, a bad setting, are not reached.
    with pytest.raises(hh.RayExtraError, match=extra):
        distributed.train(1000, house=tmp_path / "none.toml", alpha=-1, out=tmp_path / "p.sqlite")
    with pytest.raises(hh.RayExtraError, match="needs Ray Tune"):
        hh.sweep({"alpha": 0.5}, 1000, house=tmp_path / "none.toml")
    config = tmp_path / "sweep.toml"
    config.write_text("episodes = 1000\n")
    with pytest.raises(hh.RayExtraError, match=r"python -m househelper.sweep needs Ray Tune"):
        sweep_main([str(config)])
    # The plan of the parts and the rest of the package need no Ray.
    assert len(distributed.plan_parts(workers=2)) == 8
    assert not list(tmp_path.glob("*.sqlite"))
