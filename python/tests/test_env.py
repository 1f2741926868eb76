"""``HouseEnv``: the Gymnasium API, SPEC §3's endings and rewards, seeding, the model."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import househelper as hh

#: A corridor where the obstacle at (0,0) is boxed in by the human at (1,0).
CORRIDOR = "width = 5\nheight = 1\n[start]\nrobot = [4, 0]\nobstacle = [0, 0]\nhuman = [1, 0]\nball = [3, 0]\n"


def default_with_start(robot: str, obstacle: str, human: str, ball: str) -> hh.House:
    toml = hh.House.default().to_toml().split("[start]")[0]
    return hh.House.from_toml_text(f"{toml}[start]\nrobot = {robot}\nobstacle = {obstacle}\nhuman = {human}\nball = {ball}\n")


def test_gymnasium_env_checker_passes() -> None:
    check_env(gym.make("househelper/House-v0", render_mode="ansi").unwrapped)
    check_env(gym.make("househelper/House-v0", render_mode="rgb_array").unwrapped)
    check_env(hh.HouseEnv(hh.House.from_toml_text(CORRIDOR), start="layout", max_steps=5))


def test_registered_with_gymnasium() -> None:
    env = gym.make("househelper/House-v0", max_steps=7)
    assert isinstance(env.unwrapped, hh.HouseEnv)
    assert env.observation_space == gym.spaces.Discrete(33**3 * 44)
    assert env.action_space == gym.spaces.Discrete(4)
    state, info = env.reset(seed=3)
    assert hh.House.default().decode(state) == {k: info[k] for k in ("robot", "obstacle", "human", "ball", "holding")}
    assert info["steps"] == 0 and info["outcome"] is None
    env.close()


def test_the_same_seed_plays_the_same_episode() -> None:
    def play(seed: int) -> list[int]:
        env = hh.HouseEnv()
        state, _ = env.reset(seed=seed)
        states = [state]
        for i in range(100):
            state, _, terminated, truncated, _ = env.step(i % 4)
            states.append(state)
            if terminated or truncated:
                break
        return states

    assert play(11) == play(11)
    assert play(11) != play(12)


def test_success_is_terminal_with_reward_1() -> None:
    env = hh.HouseEnv(hh.House.from_toml_text(CORRIDOR), start="layout")
    env.reset(seed=0)
    steps = [env.step(hh.Action.LEFT) for _ in range(3)]
    assert [s[1:4] for s in steps] == [(0.0, False, False), (0.0, False, False), (1.0, True, False)]
    assert steps[0][4]["holding"] is True, "stepping onto the ball grasps it"
    assert steps[2][4]["outcome"] == "success"
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)


def test_empty_handed_and_collision_are_terminal_with_reward_minus_1() -> None:
    corridor = CORRIDOR.replace("robot = [4, 0]", "robot = [3, 0]").replace("ball = [3, 0]", "ball = [4, 0]")
    env = hh.HouseEnv(hh.House.from_toml_text(corridor), start="layout")
    env.reset(seed=0)
    assert env.step(hh.Action.LEFT)[1:3] == (0.0, False)
    _, reward, terminated, truncated, info = env.step(hh.Action.LEFT)
    assert (reward, terminated, truncated, info["outcome"]) == (-1.0, True, False, "empty_handed")
    env = hh.HouseEnv(default_with_start("[4, 1]", "[5, 1]", "[4, 4]", "[8, 4]"), start="layout")
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(hh.Action.RIGHT)
    assert (reward, terminated, info["outcome"]) == (-1.0, True, "collision")


def test_the_step_limit_truncates() -> None:
    env = hh.HouseEnv(start="layout", max_steps=2)
    env.reset(seed=5)
    # Bumping at (0,0): the obstacle, 6 cells away, cannot reach the robot in 2 steps.
    assert env.step(hh.Action.UP)[1:4] == (0.0, False, False)
    _, reward, terminated, truncated, info = env.step(hh.Action.UP)
    assert (reward, terminated, truncated, info["steps"], info["robot"]) == (0.0, False, True, 2, (0, 0))
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)


def test_rewards_can_be_changed() -> None:
    env = hh.HouseEnv(hh.House.from_toml_text(CORRIDOR), start="layout", rewards={"success": 5.0, "step": -0.1})
    env.reset(seed=0)
    assert [env.step(2)[1] for _ in range(3)] == pytest.approx([-0.1, -0.1, 5.0])
    with pytest.raises(ValueError, match="unknown reward"):
        hh.HouseEnv(rewards={"bonus": 1.0})


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="render_mode 'human'"):
        hh.HouseEnv(render_mode="human")
    with pytest.raises(ValueError, match="start `corner`"):
        hh.HouseEnv(start="corner")
    with pytest.raises(ValueError, match=r"\[start\] table"):
        hh.HouseEnv(hh.House.from_toml_text("width = 4\nheight = 3\n"), start="layout")
    env = hh.HouseEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action `4`"):
        env.step(4)


def test_render_modes_are_the_cli_renderers() -> None:
    assert hh.HouseEnv.metadata["render_modes"] == ["ansi", "rgb_array"]
    env = hh.HouseEnv(start="layout", render_mode="ansi")
    env.reset(seed=0)
    text = env.render()
    assert "\x1b[" in text, "ANSI colours"
    plain = re.sub(r"\x1b\[[0-9;]*m", "", text).splitlines()
    assert plain[0].split() == [str(x) for x in range(9)], "column numbers"
    assert plain[1].split() == ["0", "R", ".", ".", ".", ".", ".", ".", ".", "S"]
    rgb_env = hh.HouseEnv(start="layout", render_mode="rgb_array")
    rgb_env.reset(seed=0)
    frame = rgb_env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert np.array_equal(frame, hh.render()), "the same picture as render() at the Table 1 start"
    rgb_env.step(hh.Action.RIGHT)
    assert rgb_env.render().shape == frame.shape and not np.array_equal(rgb_env.render(), frame)


def test_render_draws_situations_and_refuses_bad_ones(tmp_path: Path) -> None:
    house = hh.House.default()
    image = hh.render(house, robot=(1, 0), obstacle=(5, 1), human=(4, 4), ball=None, cell_px=20)
    assert image is not None and image.shape[2] == 3
    assert image.shape[0] < hh.render(house, cell_px=40).shape[0], "cell_px scales the picture"
    out = tmp_path / "house.png"
    assert hh.render(house, out=out) is None
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = tmp_path / "house.svg"
    hh.render(house, out=svg)
    assert svg.read_text().lstrip().startswith("<svg")
    with pytest.raises(hh.SituationError, match="robot"):
        hh.render(house, robot=(8, 0), obstacle=(5, 1), human=(4, 4), ball=(8, 4))
    with pytest.raises(ValueError, match="all of robot, obstacle and human"):
        hh.render(house, robot=(0, 0))
    with pytest.raises(ValueError, match="cell size"):
        hh.render(house, cell_px=2)
    with pytest.raises(ValueError, match=".png"):
        hh.render(house, out=tmp_path / "house.bmp")
    with pytest.raises(OSError):
        hh.render(house, out=tmp_path / "missing" / "house.png")
    with pytest.raises(ValueError, match="no \\[start\\]"):
        hh.render(hh.House.from_toml_text("width = 4\nheight = 3\n"))


def test_transitions_are_the_exact_model_and_agree_with_steps() -> None:
    env = hh.HouseEnv(start="layout")
    start, _ = env.reset(seed=0)
    t = env.transitions(start, hh.Action.RIGHT)
    assert (t.success, t.collision, t.empty_handed) == (0.0, 0.0, 0.0)
    assert sorted(p for _, p in t.next) == [0.25] * 4, "the obstacle at (5,1) has 4 free moves"
    seen: Counter[int] = Counter()
    for seed in range(2000):
        env.reset(seed=seed)
        seen[env.step(hh.Action.RIGHT)[0]] += 1
    assert set(seen) == {s for s, _ in t.next}
    assert all(abs(n / 2000 - 0.25) < 0.05 for n in seen.values())
    house = hh.House.default()
    next_to = house.encode((4, 1), (5, 1), (4, 4), (8, 4))
    assert env.transitions(next_to, hh.Action.RIGHT).collision == 1.0
    with pytest.raises(ValueError, match="outside the state space"):
        env.transitions(house.state_count, 0)
    with pytest.raises(ValueError, match="action `-1`"):
        env.transitions(0, -1)
