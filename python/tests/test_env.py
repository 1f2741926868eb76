"""``HouseEnv``: the Gymnasium API, SPEC §3's endings and rewards, seeding, the model."""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import househelper as hh
from househelper.env import MAX_EPISODE_STEPS, OUTCOMES

#: A corridor where the obstacle at (0,0) is boxed in by the human at (1,0).
CORRIDOR = "width = 5\nheight = 1\n[start]\nrobot = [4, 0]\nobstacle = [0, 0]\nhuman = [1, 0]\nball = [3, 0]\n"


def default_with_start(robot: str, obstacle: str, human: str, ball: str) -> hh.House:
    toml = hh.House.default().to_toml().split("[start]")[0]
    return hh.House.from_toml_text(f"{toml}[start]\nrobot = {robot}\nobstacle = {obstacle}\nhuman = {human}\nball = {ball}\n")


def situation_of(info: dict[str, Any]) -> hh.Situation:
    """The situation in an ``info`` of numbers, as ``House.decode`` gives it."""
    rx, ry, ox, oy, hx, hy, bx, by = info["situation"].tolist()
    held = (bx, by) == (-1, -1)
    return {"robot": (rx, ry), "obstacle": (ox, oy), "human": (hx, hy), "ball": None if held else (bx, by), "holding": held}


def steps_that_go_on(env: hh.HouseEnv, steps: int) -> Iterator[tuple[int, dict[str, Any]]]:
    """The observation and info of each of ``steps`` random steps that did not end an
    episode (one that ended is followed by a reset)."""
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
            continue
        yield obs, info


def test_gymnasium_env_checker_passes() -> None:
    check_env(gym.make("househelper/House-v0", render_mode="ansi").unwrapped)
    check_env(gym.make("househelper/House-v0", render_mode="rgb_array").unwrapped)
    check_env(hh.HouseEnv(hh.House.from_toml_text(CORRIDOR), start="layout", max_steps=5))


def test_registered_with_gymnasium() -> None:
    env = gym.make("househelper/House-v0", max_steps=7)
    assert isinstance(env.unwrapped, hh.HouseEnv)
    assert env.spec is not None and env.spec.max_episode_steps == MAX_EPISODE_STEPS == 100
    assert env.observation_space == gym.spaces.Discrete(33**3 * 44)
    assert env.action_space == gym.spaces.Discrete(4)
    state, info = env.reset(seed=3)
    assert hh.House.default().decode(state) == situation_of(info) == env.unwrapped.situation
    assert info["steps"] == 0 and info["outcome"] == 0
    env.close()


def test_time_limit_truncates_the_registered_env_and_max_steps_the_bare_one() -> None:
    # Bumping right at (4,0) next to the ball: holding it, the boxed-in obstacle never
    # reaches the robot, so only a step limit ends the episode.
    corridor = hh.House.from_toml_text(CORRIDOR)

    def truncated_at(env: gym.Env[int, int], steps: int = 1000) -> int | None:
        env.reset(seed=0)
        for i in range(1, steps + 1):
            _, _, terminated, truncated, info = env.step(hh.Action.RIGHT)
            assert not terminated and info["steps"] == i
            if truncated:
                return i
        return None

    made = gym.make(hh.ENV_ID, house=corridor, start="layout")
    assert any(isinstance(w, gym.wrappers.TimeLimit) for w in _wrappers(made)), "Gymnasium's TimeLimit truncates"
    assert isinstance(made.unwrapped, hh.HouseEnv) and made.unwrapped.max_steps is None
    assert truncated_at(made) == 100
    assert truncated_at(gym.make(hh.ENV_ID, house=corridor, start="layout", max_episode_steps=7)) == 7
    assert truncated_at(hh.HouseEnv(corridor, start="layout")) is None, "a bare HouseEnv has no limit of its own"
    assert truncated_at(hh.HouseEnv(corridor, start="layout", max_steps=7)) == 7
    sim = hh.Simulator(corridor, start="layout", max_steps=None)
    sim.reset()
    assert not any(sim.step(hh.Action.RIGHT)[3] for _ in range(500))
    for bad in (0, -3):
        with pytest.raises(ValueError, match=f"max_steps `{bad}` must be at least 1, or None"):
            hh.HouseEnv(max_steps=bad)


def _wrappers(env: gym.Env[int, int]) -> list[gym.Env[int, int]]:
    out = [env]
    while isinstance(env, gym.Wrapper):
        env = env.env
        out.append(env)
    return out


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
    assert situation_of(steps[0][4])["holding"] is True, "stepping onto the ball grasps it"
    assert OUTCOMES[steps[2][4]["outcome"]] == "success"
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)


def test_empty_handed_and_collision_are_terminal_with_reward_minus_1() -> None:
    corridor = CORRIDOR.replace("robot = [4, 0]", "robot = [3, 0]").replace("ball = [3, 0]", "ball = [4, 0]")
    env = hh.HouseEnv(hh.House.from_toml_text(corridor), start="layout")
    env.reset(seed=0)
    assert env.step(hh.Action.LEFT)[1:3] == (0.0, False)
    _, reward, terminated, truncated, info = env.step(hh.Action.LEFT)
    assert (reward, terminated, truncated, OUTCOMES[info["outcome"]]) == (-1.0, True, False, "empty_handed")
    env = hh.HouseEnv(default_with_start("[4, 1]", "[5, 1]", "[4, 4]", "[8, 4]"), start="layout")
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(hh.Action.RIGHT)
    assert (reward, terminated, OUTCOMES[info["outcome"]]) == (-1.0, True, "collision")


def test_the_step_limit_truncates() -> None:
    env = hh.HouseEnv(start="layout", max_steps=2)
    env.reset(seed=5)
    # Bumping at (0,0): the obstacle, 6 cells away, cannot reach the robot in 2 steps.
    assert env.step(hh.Action.UP)[1:4] == (0.0, False, False)
    _, reward, terminated, truncated, info = env.step(hh.Action.UP)
    assert (reward, terminated, truncated, info["steps"], info["situation"][:2].tolist()) == (0.0, False, True, 2, [0, 0])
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
    assert plain[1].split() == ["0", "R", ".", ".", ".", ".", ".", ".", ".", "T"], "T: the stove, S is the sofa's"
    assert plain[-1] == "R robot  O obstacle  H human  b ball  B bed  S sofa  T stove  A table  C chair"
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
    with pytest.raises(TypeError, match="all of robot, obstacle and human"):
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


def terminal(house: hh.House, actions: list[int]) -> tuple[hh.HouseEnv, int, dict[str, Any]]:
    """The terminal step of ``actions`` from the layout's start, for the first seed
    (of 200) whose obstacle moves make it one."""
    for seed in range(200):
        env = hh.HouseEnv(house, start="layout")
        env.reset(seed=seed)
        for a in actions:
            state, _, terminated, _, info = env.step(a)
            if terminated:
                return env, state, info
    raise AssertionError("no terminal step")


L, R, D = hh.Action.LEFT, hh.Action.RIGHT, hh.Action.DOWN


@pytest.mark.parametrize(
    ("house", "actions", "outcome", "end", "why"),
    [
        # SPEC §3.3-4: the ball grasped at (3,0) on the way to the human at (1,0).
        (CORRIDOR, [L, L, L], "success", ((1, 0), (0, 0), (1, 0), None), "the end of meeting the human"),
        # The robot meets the human with the ball left at (4,0).
        (
            CORRIDOR.replace("robot = [4, 0]", "robot = [3, 0]").replace("ball = [3, 0]", "ball = [4, 0]"),
            [L, L],
            "empty_handed",
            ((1, 0), (0, 0), (1, 0), (4, 0)),
            "the end of meeting the human",
        ),
        # SPEC §3.2: the robot walks into the obstacle next to the ball: no grasp.
        (("[6, 3]", "[7, 3]", "[4, 4]", "[8, 3]"), [R], "collision", ((7, 3), (7, 3), (4, 4), (8, 3)), "a collision's end"),
        # SPEC §3.6: the robot grasps the ball at (3,2) from (3,1), then the obstacle
        # at (4,1) moves onto (3,1) (one of its 4 moves).
        (("[3, 0]", "[4, 1]", "[4, 4]", "[3, 2]"), [D], "collision", ((3, 1), (3, 1), (4, 4), None), "a collision's end"),
    ],
    ids=["success", "empty-handed", "robot-walks-into-obstacle", "obstacle-moves-onto-robot"],
)
def test_a_terminal_observation_is_the_situation_the_step_ended_in(
    house: str | tuple[str, str, str, str], actions: list[int], outcome: str, end: tuple[Any, ...], why: str
) -> None:
    h = hh.House.from_toml_text(house) if isinstance(house, str) else default_with_start(*house)
    env, state, info = terminal(h, actions)
    robot, obstacle, human, ball = end
    expect: hh.Situation = {"robot": robot, "obstacle": obstacle, "human": human, "ball": ball, "holding": ball is None}
    assert OUTCOMES[info["outcome"]] == outcome
    assert h.decode(state) == expect, "the observation"
    assert env.situation == expect, "env.situation"
    # The info holds the situation the policy acts in next: the next episode's start
    # (the layout's here), where reset() begins.
    assert situation_of(info) == h.start
    assert h.decode(env.reset()[0]) == h.start
    assert info["steps"] == len(actions)
    for a in hh.Action:
        with pytest.raises(hh.SituationError, match=rf"state `{state}` is not a state a step starts from \({why}\)"):
            env.transitions(state, a)


def test_transitions_refuse_situations_no_episode_reaches() -> None:
    house = hh.House.default()
    env = hh.HouseEnv()
    # The obstacle never enters the human's cell: encode() refuses it, so build the index.
    free = len(house.free_cells)
    o = house.free_cells.index((5, 1))
    state = ((o * (len(house.ball_cells) + 1) + 0) * free + o) * free + 0
    assert house.decode(state)["obstacle"] == house.decode(state)["human"] == (5, 1)
    with pytest.raises(ValueError, match="no episode reaches"):
        env.transitions(state, 0)


def test_info_is_numbers_that_vector_envs_batch_into_plain_arrays() -> None:
    env = hh.HouseEnv()
    _, info = env.reset(seed=1)
    assert set(info) == {"situation", "steps", "outcome"}
    assert info["situation"].dtype == np.int64 and info["situation"].shape == (8,)
    assert type(info["steps"]) is int and type(info["outcome"]) is int
    # The situation is a row of Policy.best_actions's batch, the same as env.situation
    # (before a terminal step).
    assert situation_of(info) == env.situation
    # The outcome codes are the names of the Simulator's steps.
    sim = hh.Simulator(hh.House.default(), seed=4)
    ends: Counter[str | None] = Counter()
    rng = np.random.default_rng(0)
    for _ in range(300):
        sim.reset()
        done = False
        while not done:
            _, _, terminated, truncated, name = sim.step(int(rng.integers(4)))
            code = sim.info()["outcome"]
            assert OUTCOMES[code] == name
            ends[name] += 1
            done = terminated or truncated
            if name is None and sim.situation()["holding"]:
                assert sim.info()["situation"][6:8].tolist() == [-1, -1], "a held ball is -1, -1"
    assert set(ends) == set(OUTCOMES), ends
    envs = gym.make_vec(hh.ENV_ID, num_envs=3, vectorization_mode="sync")
    _, infos = envs.reset(seed=0)
    for _ in range(200):
        _, _, _, _, infos = envs.step(envs.action_space.sample())
        assert all(np.asarray(v).dtype != object for v in infos.values()), {k: v.dtype for k, v in infos.items()}
    assert infos["situation"].shape == (3, 8) and infos["situation"].dtype == np.int64
    assert infos["outcome"].dtype.kind == "i" and infos["steps"].dtype.kind == "i"
    envs.close()


def test_the_env_follows_a_house_of_two_obstacles() -> None:
    text = hh.House.default().to_toml().replace("obstacle = [5, 1]", "obstacles = [[5, 1], [3, 0]]")
    house = hh.House.from_toml_text(text)
    env = gym.make(hh.ENV_ID, house=house, start="layout")
    assert env.observation_space == gym.spaces.Discrete(house.state_count)
    state, info = env.reset(seed=2)
    assert info["situation"].tolist() == [0, 0, 3, 0, 5, 1, 4, 4, 8, 4], "robot, obstacles in reading order, human, ball"
    assert house.decode(state)["obstacles"] == [(3, 0), (5, 1)]
    t = env.unwrapped.transitions(state, hh.Action.RIGHT)  # type: ignore[attr-defined]
    assert abs(t.success + t.collision + t.empty_handed + sum(p for _, p in t.next) - 1.0) < 1e-12
    after, _, terminated, _, _ = env.step(hh.Action.RIGHT)
    assert terminated or after in {s for s, _ in t.next}, "the step lands where the model says"
    env.close()


def test_a_house_without_a_dense_index_is_observed_by_its_situations_rows() -> None:
    # 400 free cells and two obstacles: 5.1e12 states, past the 32-bit index.
    house = hh.House.from_toml_text("width = 20\nheight = 20\n[obstacles]\ncount = 2\n")
    assert house.state_count > 2**32 - 1
    env = hh.HouseEnv(house)
    assert env.observation_space == gym.spaces.Box(-1, 19, (10,), np.int64)
    obs, info = env.reset(seed=3)
    assert obs.tolist() == info["situation"].tolist(), "a live observation is the row the policy acts in"
    rng = np.random.default_rng(1)
    ends = 0
    while ends < 3:
        obs, _, terminated, truncated, info = env.step(int(rng.integers(4)))
        assert env.observation_space.contains(obs)
        s = env.situation
        cells = [s["robot"], *s["obstacles"], s["human"]]  # type: ignore[misc]
        row = [v for c in cells for v in c] + list(s["ball"] or (-1, -1))
        assert obs.tolist() == row, "the observation is the situation the step ended in"
        if terminated or truncated:
            ends += 1
            assert env.reset()[0].tolist() == info["situation"].tolist(), "reset begins from the info's start"
    # The same seed and actions, the same rows; the dense index is refused by name.
    again = hh.HouseEnv(house)
    assert again.reset(seed=3)[0].tolist() == hh.HouseEnv(house).reset(seed=3)[0].tolist()
    with pytest.raises(ValueError, match='observation="state" \\(dense state indices'):
        hh.HouseEnv(house, observation="state")
    with pytest.raises(ValueError, match="observation `pixels` must be"):
        hh.HouseEnv(observation="pixels")
    # Any house may be observed so; the default house's row is its info's.
    rows = hh.HouseEnv(observation="situation")
    assert rows.observation_space == gym.spaces.Box(-1, 8, (8,), np.int64)
    first, info = rows.reset(seed=0)
    assert first.tolist() == info["situation"].tolist()


def test_after_a_terminal_step_the_info_is_the_start_reset_begins_from() -> None:
    env = hh.HouseEnv()
    env.reset(seed=5)
    starts = []
    rng = np.random.default_rng(0)
    while len(starts) < 20:
        state, _, terminated, _, info = env.step(int(rng.integers(4)))
        if terminated:
            ended = env.situation
            assert hh.House.default().decode(state) == ended, "the observation is where it ended"
            assert situation_of(info) != ended
            start, after = env.reset()
            assert situation_of(info) == situation_of(after) == hh.House.default().decode(start)
            starts.append(start)
    # The same seed gives the same starts: the start drawn at the terminal step is the
    # generator's next draw, as a reset would draw it.
    again = hh.HouseEnv()
    again.reset(seed=5)
    rng = np.random.default_rng(0)
    replayed = []
    while len(replayed) < 20:
        _, _, terminated, _, _ = again.step(int(rng.integers(4)))
        if terminated:
            replayed.append(again.reset()[0])
    assert replayed == starts
    # A seed given to reset draws its own start, as on a fresh env.
    fresh = hh.HouseEnv().reset(seed=99)[0]
    assert again.reset(seed=99)[0] == fresh


def test_the_documented_vector_loop_runs_over_the_ends_of_episodes(policy: hh.Policy) -> None:
    # The loop of the docs: the policy's moves from info["situation"], with the vector
    # env's (next-step) autoreset. Each row describes the situation the policy acts in
    # next: after a terminal step, the start the env is reset to.
    envs = gym.make_vec(hh.ENV_ID, num_envs=8)
    house = hh.House.default()
    obs, info = envs.reset(seed=3)
    ended = resets = 0
    terminated = np.zeros(8, dtype=bool)
    for _ in range(400):
        rows, reset = info["situation"], terminated
        obs, _, terminated, truncated, info = envs.step(policy.best_actions(rows))
        for i in np.flatnonzero(reset):
            # This env was reset on this step, after its terminal step: to the start
            # the last row showed.
            assert house.decode(int(obs[i])) == situation_of({"situation": rows[i]})
            resets += 1
        ended += int(terminated.sum())
        live = ~terminated
        # Elsewhere the row is the observation's situation: best_actions and act agree.
        assert np.array_equal(policy.best_actions(info["situation"][live]), policy.act(obs[live]))
    assert ended > 50, "the loop went through many terminal steps"
    assert resets > 50, "resets were checked against the rows that announced them"
    envs.close()
    # One env, through Gymnasium's Autoreset wrapper: the same loop.
    env = gym.wrappers.Autoreset(gym.make(hh.ENV_ID))
    _, one = env.reset(seed=1)
    ends = 0
    for _ in range(300):
        _, _, terminated, _, one = env.step(policy.best_actions(one["situation"][None])[0])
        ends += terminated
    assert ends > 5


def test_a_trained_policy_runs_in_the_env_in_one_line() -> None:
    # policy.act(obs) is the policy's move for a vector env's observations: the env's
    # own loop then measures the policy's success as its evaluation does.
    trained = hh.train(1e6, seed=3, eval_episodes=20000).default
    policy, expect = trained.policy, trained.evaluation["success"]
    envs = gym.make_vec(hh.ENV_ID, num_envs=8)
    obs, info = envs.reset(seed=11)
    outcomes: Counter[str | None] = Counter()
    while sum(outcomes.values()) < 2000:
        obs, _, terminated, truncated, info = envs.step(policy.act(obs))
        outcomes.update(OUTCOMES[int(info["outcome"][i])] for i in np.flatnonzero(terminated | truncated))
    envs.close()
    episodes = sum(outcomes.values())
    success = outcomes["success"] / episodes
    error = (expect * (1 - expect) / episodes) ** 0.5
    assert abs(success - expect) < 4 * error, (success, expect, outcomes)
    assert expect > 0.85


def test_on_a_heading_house_the_observation_and_info_carry_headings() -> None:
    # SPEC §10: the observation ranks the obstacle's cell with its heading, and
    # info["situation"] puts the heading's code (-1 none, else an action id) after the
    # obstacle's cell, a row of Policy.best_actions.
    house = hh.House.from_toml_text('width = 4\nheight = 3\n[obstacles]\nwalk = "heading"\nkeep = 0.8\n')
    env = hh.HouseEnv(house)
    obs, info = env.reset(seed=5)
    assert house.decode(obs)["headings"] == [None] and info["situation"].shape == (9,)
    assert info["situation"][4] == -1
    seen = set()
    for obs, info in steps_that_go_on(env, 200):
        s = house.decode(obs)
        code = -1 if s["headings"][0] is None else int(hh.Action[s["headings"][0].upper()])
        assert info["situation"].tolist() == [*s["robot"], *s["obstacle"], code, *s["human"], *(s["ball"] or (-1, -1))]
        seen.add(code)
    assert seen >= {0, 1, 2, 3}, seen


def test_on_a_goal_house_the_observation_and_info_carry_headings_never_destinations() -> None:
    # SPEC §10: a goal walker's destination is in no observation and no info: the
    # observation is the state of what a policy sees (House.encode of its cells and
    # headings), the info row a heading-walk row of 6 + 3K numbers.
    house = hh.House.from_toml_text(
        'width = 4\nheight = 3\n[obstacles]\nwalk = "goal"\ndestinations = [[0, 0], [3, 2]]\nrationality = 2.0\n'
    )
    env = hh.HouseEnv(house)
    assert env.observation_space == gym.spaces.Discrete(house.state_count)
    obs, info = env.reset(seed=5)
    assert info["situation"].shape == (9,) and set(info) == {"situation", "steps", "outcome"}
    checked = 0
    for obs, info in steps_that_go_on(env, 200):
        s = house.decode(obs)
        assert set(s) == {"robot", "obstacle", "headings", "human", "ball", "holding"}
        assert house.encode(**s) == obs
        code = -1 if s["headings"][0] is None else int(hh.Action[s["headings"][0].upper()])
        assert info["situation"].tolist() == [*s["robot"], *s["obstacle"], code, *s["human"], *(s["ball"] or (-1, -1))]
        checked += 1
    assert checked > 50, f"only {checked} of 200 steps went on"
    with pytest.raises(ValueError, match="destinations that no state holds"):
        env.transitions(obs, 0)
