"""``HouseEnv``: the house task (SPEC §3) as a Gymnasium environment, stepped by the
Rust simulator, registered as ``househelper/House-v0``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, SupportsInt, cast

import gymnasium as gym
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from ._native import House, Simulator, Transitions
from ._types import Situation

#: Environment id for ``gymnasium.make``.
ENV_ID = "househelper/House-v0"

_REWARD_KEYS = ("success", "collision", "empty_handed", "step")


def _render_ansi(env: HouseEnv) -> str:
    """The situation as a text grid in ANSI colours, with column and row numbers:
    furniture initials, ``.`` free, ``R`` robot, ``O`` obstacle, ``H`` human, ``b``
    ball (the text of ``househelper replay``)."""
    return env._sim.render_text(ansi=True)


def _render_rgb(env: HouseEnv) -> Any:
    """The situation as an RGB ``uint8`` array ``(height, width, 3)``, 40 pixels a
    cell (the picture of ``househelper render``)."""
    return env._sim.render_rgb(40)


# One function per render mode, all drawn by the Rust renderer of the command line.
_RENDERERS: dict[str, Callable[[HouseEnv], Any]] = {"ansi": _render_ansi, "rgb_array": _render_rgb}


class HouseEnv(gym.Env[int, int]):
    """The house task of SPEC §3 as a Gymnasium environment.

    - Observation: ``Discrete(house.state_count)``, the dense state index (as in the
      policy file's ``state`` column and ``House.encode``); ``info`` holds the decoded
      situation (``robot``, ``obstacle``, ``human``, ``ball``, ``holding``), ``steps`` and
      ``outcome`` (``"success"``, ``"collision"``, ``"empty_handed"`` on a terminal
      step, else ``None``).
    - Actions: ``Discrete(4)``, ids of ``Action`` (0 up, 1 down, 2 left, 3 right).
    - ``terminated`` on success, collision or empty-handed; ``truncated`` on step
      ``max_steps`` of an episode that did not end (the learner still bootstraps from
      that last state). A terminal step's observation is the state it started from.
    - Rewards: SPEC §4 (``+1`` success, ``-1`` collision, ``-1`` empty-handed, ``0``
      otherwise) unless ``rewards`` overrides some of ``success``, ``collision``,
      ``empty_handed``, ``step``.
    - ``reset(seed=s)`` seeds the Rust ``Pcg64Mcg`` generator with ``s`` (modulo
      2**64); without a seed the first reset seeds it from Gymnasium's ``np_random``.
      Starts are uniform over all valid starts, or the layout's with ``start="layout"``.
    - ``render_mode="ansi"``: ``render()`` returns the situation as text in ANSI
      colours; ``render_mode="rgb_array"``: an RGB ``uint8`` array of shape
      ``(height, width, 3)``. Both come from the command line's renderer.
    """

    metadata: dict[str, Any] = {"render_modes": list(_RENDERERS), "render_fps": 4}

    def __init__(
        self,
        house: House | None = None,
        *,
        max_steps: int = 100,
        start: str = "uniform",
        rewards: Mapping[str, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        """An environment for ``house`` (the default house when ``None``)."""
        if render_mode is not None and render_mode not in _RENDERERS:
            raise ValueError(f"render_mode {render_mode!r} is not one of {list(_RENDERERS)}")
        unknown = set(rewards or {}) - set(_REWARD_KEYS)
        if unknown:
            raise ValueError(f"unknown reward {sorted(unknown)}; the rewards are {', '.join(_REWARD_KEYS)}")
        self.house: House = house if house is not None else House.default()
        self.max_steps = max_steps
        self.rewards: dict[str, float] = {"success": 1.0, "collision": -1.0, "empty_handed": -1.0, "step": 0.0}
        self.rewards.update(rewards or {})
        r = self.rewards
        self._sim = Simulator(
            self.house,
            max_steps=max_steps,
            start=start,
            success=r["success"],
            collision=r["collision"],
            empty_handed=r["empty_handed"],
            step=r["step"],
        )
        # Observations and actions are plain ints (as in Gymnasium's toy-text envs).
        self.observation_space = cast("spaces.Space[int]", spaces.Discrete(self.house.state_count))
        self.action_space = cast("spaces.Space[int]", spaces.Discrete(4))
        self.render_mode = render_mode
        self._seeded = False
        self._running = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        """Starts an episode; returns its state and ``info``."""
        super().reset(seed=seed)
        if seed is not None:
            self._sim.seed(seed % 2**64)
        elif not self._seeded:
            self._sim.seed(int(self.np_random.integers(2**63)))
        self._seeded = True
        state = self._sim.reset()
        self._running = True
        return state, self._info(None)

    def step(self, action: SupportsInt) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """One step of SPEC §3; returns ``(state, reward, terminated, truncated, info)``."""
        if not self._running:
            raise ResetNeeded("the episode is over (or not started): call reset() first")
        state, reward, terminated, truncated, outcome = self._sim.step(int(action))
        self._running = not (terminated or truncated)
        return state, reward, terminated, truncated, self._info(outcome)

    def render(self) -> Any:
        """The current situation in ``render_mode`` (``None`` without a mode)."""
        if self.render_mode is None:
            gym.logger.warn("HouseEnv.render() was called without a render_mode")
            return None
        return _RENDERERS[self.render_mode](self)

    def transitions(self, state: int, action: int) -> Transitions:
        """The exact outcomes of ``action`` from ``state`` (SPEC §3): probabilities of
        success, collision, empty-handed and of each next state. The rewards are in
        ``self.rewards``."""
        return self._sim.transitions(state, action)

    @property
    def situation(self) -> Situation:
        """The current situation."""
        return self._sim.situation()

    def _info(self, outcome: str | None) -> dict[str, Any]:
        info: dict[str, Any] = dict(self._sim.situation())
        info["steps"] = self._sim.steps
        info["outcome"] = outcome
        return info


def register() -> None:
    """Registers ``househelper/House-v0`` with Gymnasium (done on import)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="househelper.env:HouseEnv")


register()
