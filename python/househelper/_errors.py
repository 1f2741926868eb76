"""The exceptions of househelper: the policy file's, the layout's and the situation's
are ``ValueError``; a Ray cluster that cannot be reached is a ``ConnectionError`` (an
``OSError``); the ``ray`` extra missing is a ``ModuleNotFoundError``."""

from __future__ import annotations


class PolicyFileError(ValueError):
    """A file that is not a househelper policy file, has a schema version this
    househelper cannot read, or is damaged."""


class UnknownRunError(PolicyFileError, KeyError):
    """A run id the policy file does not have (a ``KeyError`` too)."""

    def __str__(self) -> str:
        # KeyError would quote the message.
        return str(self.args[0]) if self.args else ""


class LayoutError(ValueError):
    """A house layout that is not valid: the message names the problem and the cell."""


class SituationError(ValueError):
    """A situation that cannot occur: a position outside the house, on furniture, or
    shared by two objects. The message names the object and the cell."""


class RayConnectionError(ConnectionError):
    """A Ray cluster that did not answer at its address within the time allowed, or a
    Ray that would not stay on the loopback address: the message names the address."""


class RayExtraError(ModuleNotFoundError):
    """Ray (``ray[tune]``), which ``distributed`` and ``sweep`` need, is not installed:
    the message names the missing module and the ``ray`` extra that brings it."""
