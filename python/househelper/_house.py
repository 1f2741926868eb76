"""A ``house=`` argument of the pure-Python parts: a ``House``, or the path of a layout
file, as the native functions take it."""

from __future__ import annotations

import os

from ._native import House

#: What a ``house=`` argument accepts: a ``House``, or a layout file's path.
HouseLike = House | str | os.PathLike[str]


def house_arg(house: HouseLike | None, what: str = "house") -> House:
    """``house`` as a ``House``: the default house for ``None``, a layout file read by
    ``House.from_toml`` for a ``str`` or an ``os.PathLike``; ``TypeError`` naming
    ``what`` for anything else (the words of the native functions)."""
    if house is None:
        return House.default()
    if isinstance(house, House):
        return house
    if isinstance(house, (str, os.PathLike)):
        return House.from_toml(house)
    raise TypeError(f"{what} must be a House or the path of a layout file (a str or an os.PathLike), not {house!r}")
