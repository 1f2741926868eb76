"""``House``: the default house of SPEC §1, layout files and the state index."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import househelper as hh
from househelper.env import OUTCOMES


def test_default_house_is_table_1() -> None:
    h = hh.House.default()
    assert (h.width, h.height) == (9, 5)
    assert h.furniture == {
        "bed": [(0, 3), (0, 4), (1, 3), (1, 4)],
        "sofa": [(2, 2), (2, 3), (2, 4)],
        "stove": [(8, 0), (8, 1)],
        "table": [(8, 3), (8, 4)],
        "chair": [(6, 4)],
    }
    assert len(h.free_cells) == 33
    assert len(h.ball_cells) == 43
    assert (0, 4) not in h.ball_cells and (8, 4) in h.ball_cells
    assert h.state_count == 33**3 * 44
    assert h.valid_start_count == 1_309_440
    assert h.start == {"robot": (0, 0), "obstacle": (5, 1), "human": (4, 4), "ball": (8, 4), "holding": False}
    assert h.is_free((0, 0)) and not h.is_free((0, 3)) and not h.is_free((9, 0)) and not h.is_free((-1, 0))
    assert h.furniture_at((2, 2)) == "sofa"
    assert h.furniture_at((3, 3)) is None


def test_layout_files_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "house.toml"
    path.write_text(hh.House.default().to_toml())
    h = hh.House.from_toml(path)
    assert h == hh.House.default()
    assert hh.House.from_toml_text(h.to_toml()) == h
    small = hh.House.from_toml_text("width = 4\nheight = 3\n")
    assert small != h and small.start is None and small.furniture == {}


def test_bad_layouts_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nowhere.toml"):
        hh.House.from_toml(tmp_path / "nowhere.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("width = 9\nheight = 5\n[[furniture]]\nname = \"bed\"\ncells = [[9, 0]]\n")
    with pytest.raises(hh.LayoutError, match=r"furniture `bed` cell `\(9,0\)` is outside the 9x5 house") as e:
        hh.House.from_toml(bad)
    assert str(bad) in str(e.value)
    bad.write_bytes(b"width = 9\nheight = 5\n\xff\n")
    with pytest.raises(hh.LayoutError, match="not UTF-8"):
        hh.House.from_toml(bad)
    with pytest.raises(ValueError, match="colour"):
        hh.House.from_toml_text("width = 3\nheight = 3\ncolour = 1\n")


def test_encode_and_decode_are_inverse() -> None:
    h = hh.House.default()
    state = h.encode(robot=(0, 0), obstacle=(5, 1), human=(4, 4), ball=(8, 4))
    assert h.decode(state) == h.start
    held = h.encode((0, 0), (5, 1), (4, 4), None, holding=True)
    assert h.encode((0, 0), (5, 1), (4, 4), None) == held
    assert h.encode((0, 0), (5, 1), (4, 4), (-1, -1)) == held, "the batch's spelling of held"
    assert held != state
    assert h.decode(held)["holding"] is True and h.decode(held)["ball"] is None
    for s in range(0, h.state_count, 9973):
        d = h.decode(s)
        if h.is_free(d["robot"]) and len({d["robot"], d["obstacle"], d["human"]}) == 3 and d["ball"] not in (
            d["robot"],
            d["human"],
        ):
            assert h.encode(d["robot"], d["obstacle"], d["human"], d["ball"]) == s
    with pytest.raises(hh.SituationError, match="outside the state space"):
        h.decode(h.state_count)
    with pytest.raises(hh.SituationError, match=r"human cell `\(0,4\)` is on furniture `bed`"):
        h.encode((0, 0), (5, 1), (0, 4), (8, 4))


def test_plan_marks_the_objects() -> None:
    h = hh.House.default()
    assert h.plan().splitlines()[0] == ". . . . . . . . T"
    assert h.plan().splitlines()[5] == "B bed  S sofa  T stove  A table  C chair"
    start = h.encode((0, 0), (5, 1), (4, 4), (8, 4))
    lines = h.plan(start).splitlines()
    assert lines[0] == "R . . . . . . . T"
    assert lines[4] == "B B S . H . C . b"
    assert lines[5].startswith("R robot  O obstacle  H human  b ball  B bed")


def test_a_house_pickles_and_deep_copies_so_gymnasium_make_takes_it() -> None:
    import copy
    import pickle

    import gymnasium as gym

    house = hh.House.from_toml_text("width = 5\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[2, 1]]\n")
    assert pickle.loads(pickle.dumps(house)) == house
    assert copy.deepcopy(house) == house
    env = gym.make(hh.ENV_ID, house=house)
    assert env.spec is not None and env.spec.max_episode_steps == 100
    assert env.unwrapped.house == house  # type: ignore[attr-defined]
    assert env.observation_space == gym.spaces.Discrete(house.state_count)


def test_lazy_and_refined_houses(tmp_path: Path) -> None:
    house = hh.House.default()
    assert (house.obstacles, house.stay) == (1, 0.0)
    lazy = hh.House.from_toml_text(house.to_toml().replace("[start]", "[obstacles]\nstay = 0.25\n\n[start]"))
    assert (lazy.obstacles, lazy.stay) == (1, 0.25)
    fine = house.refine(2)
    assert (fine.width, fine.height, len(fine.free_cells), len(fine.ball_cells)) == (18, 10, 132, 158)
    assert fine.start is not None and fine.start["ball"] == (16, 8)
    with pytest.raises(hh.LayoutError, match="refine factor `1` must be at least 2"):
        house.refine(1)
    with pytest.raises(hh.LayoutError, match="stay probability `1.5`"):
        hh.House.from_toml_text(house.to_toml().replace("[start]", "[obstacles]\nstay = 1.5\n\n[start]"))


def test_heading_and_goal_houses_are_read_with_headings_and_no_destination(tmp_path: Path) -> None:
    # SPEC §10: the heading and goal walks' situations carry each obstacle's heading; the
    # goal walk's destinations are in no situation and no state a policy sees.
    house = hh.House.default()
    assert house.walk == "random"
    text = house.to_toml().replace("[start]", "[obstacles]\nwalk = \"heading\"\nkeep = 0.6\n\n[start]")
    path = tmp_path / "heading.toml"
    path.write_text(text)
    heading = hh.House.from_toml(path)
    assert heading.walk == "heading" and heading.state_count == 5 * house.state_count
    start = heading.start
    assert start is not None and start["headings"] == [None]
    state = heading.encode(**{**start, "headings": ["left"]})
    assert heading.decode(state)["headings"] == ["left"]
    with pytest.raises(hh.SituationError, match="walk `heading`.*give headings="):
        heading.encode(robot=(0, 0), obstacle=(5, 1), human=(4, 4), ball=(8, 4))
    with pytest.raises(hh.SituationError, match="`sideways` is not a direction"):
        heading.encode(robot=(0, 0), obstacle=(5, 1), human=(4, 4), ball=(8, 4), headings=["sideways"])
    goal = (tmp_path / "goal.toml")
    goal.write_text(
        house.to_toml().replace(
            "[start]", "[obstacles]\nwalk = \"goal\"\ndestinations = [[0, 0], [7, 1]]\nrationality = 1.0\n\n[start]"
        )
    )
    goal_house = hh.House.from_toml(goal)
    # Its states are the policy's: the heading index of the map, no destination in them.
    assert goal_house.walk == "goal" and goal_house.state_count == heading.state_count
    where = {"robot": (0, 0), "obstacle": (5, 1), "human": (4, 4), "ball": (8, 4)}
    state = goal_house.encode(**where, headings=["up"])
    assert state == heading.encode(**where, headings=["up"])
    assert goal_house.decode(state) == {**where, "headings": ["up"], "holding": False}
    with pytest.raises(hh.SituationError, match="give headings="):
        goal_house.encode(**where)
    with pytest.raises(TypeError, match="destinations"):
        goal_house.encode(**where, headings=["up"], destinations=[0])  # type: ignore[call-arg]


def test_a_house_past_the_dense_index_is_counted_and_refused_dense_states() -> None:
    # The default house refined by 3: 8,907,344,820 states, more than a 32-bit index.
    fine = hh.House.default().refine(3)
    assert (fine.state_count, fine.slice_states) == (8_907_344_820, 297 * 297)
    dense = "the house has 8,907,344,820 states, and a whole table indexes at most 4,294,967,295"
    with pytest.raises(hh.SituationError, match=dense):
        fine.encode(robot=(0, 0), obstacle=(3, 3), human=(12, 12), ball=(24, 12))
    with pytest.raises(hh.SituationError, match=dense):
        fine.decode(5)
    with pytest.raises(ValueError, match=dense):
        hh.HouseEnv(house=fine, observation="state")
    with pytest.raises(ValueError, match=dense):
        hh.train(10, house=fine)


def test_a_refinement_too_large_is_refused_before_it_is_made() -> None:
    with pytest.raises(hh.LayoutError, match="too large"):
        hh.House.default().refine(20_000)


def test_render_draws_every_obstacle() -> None:
    text = hh.House.default().to_toml().replace("obstacle = [5, 1]", "obstacles = [[5, 1], [3, 0]]")
    house = hh.House.from_toml_text(text)
    at_start = hh.render(house, cell_px=20)
    given = hh.render(house, robot=(0, 0), obstacles=[(3, 0), (5, 1)], human=(4, 4), ball=(8, 4), cell_px=20)
    assert at_start is not None and given is not None and (at_start == given).all()
    moved = hh.render(house, robot=(0, 0), obstacles=[(3, 0), (6, 1)], human=(4, 4), ball=(8, 4), cell_px=20)
    assert moved is not None and not (moved == given).all()
    with pytest.raises(hh.SituationError, match="has 2 obstacle"):
        hh.render(house, robot=(0, 0), obstacle=(5, 1), human=(4, 4), ball=(8, 4))


def test_every_house_argument_takes_a_layout_files_path(tmp_path: Path) -> None:
    import gymnasium as gym

    from househelper import distributed

    two = hh.House.default().to_toml().replace("obstacle = [5, 1]", "obstacles = [[5, 1], [3, 0]]")
    layout = tmp_path / "two.toml"
    layout.write_text(two)
    house = hh.House.from_toml(layout)
    for given in (str(layout), layout):
        assert hh.HouseEnv(house=given).house == house
        env = gym.make(hh.ENV_ID, house=given)
        assert env.observation_space == gym.spaces.Discrete(house.state_count)
        assert hh.Simulator(given).house == house
        assert hh.train(100, house=given, eval_episodes=10).house == house
        assert hh.training_bytes(given) == hh.training_bytes(house)
        assert np.array_equal(hh.render(given), hh.render(house))
        log = tmp_path / "log.jsonl"
        assert hh.simulate(log, 2, house=given, force=True) == hh.simulate(log, 2, house=house, force=True)
        assert hh.read_experience(log, house=given) == hh.read_experience(log, house=house)
        assert distributed.plan_parts(given, 2) == distributed.plan_parts(house, 2)
        assert hh.GridMap(cell_size=1.0, house=given).width == 9
    # Anything else is refused naming the argument; a missing file naming the path.
    calls = {
        "HouseEnv": lambda h: hh.HouseEnv(house=h),
        "gym.make": lambda h: gym.make(hh.ENV_ID, house=h),
        "Simulator": lambda h: hh.Simulator(h),
        "train": lambda h: hh.train(100, house=h),
        "training_bytes": lambda h: hh.training_bytes(h),
        "render": lambda h: hh.render(h),
        "simulate": lambda h: hh.simulate(tmp_path / "x.jsonl", 2, house=h),
        "read_experience": lambda h: hh.read_experience(log, house=h),
        "plan_parts": lambda h: distributed.plan_parts(h, 2),
    }
    for call in calls.values():
        with pytest.raises(TypeError, match=r"^house must be a House or the path of a layout file \(a str or an os.PathLike\), not 3"):
            call(3)
        with pytest.raises(FileNotFoundError, match=r"cannot read layout file `.*nowhere.toml`"):
            call(str(tmp_path / "nowhere.toml"))
        bad = tmp_path / "bad.toml"
        bad.write_text("width = 0\nheight = 5\n")
        with pytest.raises(hh.LayoutError, match=r"in layout file `.*bad.toml`"):
            call(bad)


def test_a_body_and_a_pace_play_through_the_env() -> None:
    # SPEC §11: body-studio's walker is a 3 x 3 square that makes two moves a step.
    layouts = Path(__file__).resolve().parents[2] / "crates" / "core" / "layouts"
    house = hh.House.from_toml(layouts / "body-studio.toml")
    assert (house.body_size, house.pace) == (3, 2)
    assert (hh.House.default().body_size, hh.House.default().pace) == (1, 1)
    env = hh.HouseEnv(house, max_steps=20)
    ends = set()
    for seed in range(40):
        env.reset(seed=seed)
        for _ in range(20):
            _, reward, terminated, truncated, info = env.step(int(env.action_space.sample()))
            if terminated or truncated:
                ends.add(OUTCOMES[info["outcome"]] if terminated else "timeout")
                break
    assert "collision" in ends, ends
    with pytest.raises(hh.LayoutError, match="size = `2`"):
        hh.House.from_toml_text((layouts / "body-studio.toml").read_text().replace("size = 3", "size = 2"))
