"""The robot's four moves with the ids of SPEC §1 (no "stay")."""

from __future__ import annotations

from enum import IntEnum


class Action(IntEnum):
    """One of the robot's moves. The value is the action id of SPEC §1 and of the
    policy file; ``y`` grows downwards, so ``UP`` is ``(0, -1)``."""

    UP = 0
    DOWN = 1
    LEFT = 2
    RIGHT = 3

    @property
    def label(self) -> str:
        """The lowercase name used by the command line and the policy file (``"up"``)."""
        return self.name.lower()

    @property
    def delta(self) -> tuple[int, int]:
        """The move ``(dx, dy)`` in cells."""
        return _DELTAS[self.value]

    @classmethod
    def from_label(cls, label: str) -> Action:
        """The action named ``label`` (``"up"``, ``"down"``, ``"left"``, ``"right"``)."""
        try:
            return cls[label.upper()]
        except KeyError:
            raise ValueError(f"unknown action `{label}`: expected up, down, left or right") from None


_DELTAS = ((0, -1), (0, 1), (-1, 0), (1, 0))

#: The members by id; the native module returns these.
ACTIONS: tuple[Action, ...] = tuple(Action)
