"""Env-steps a second of ``househelper/House-v0`` with random actions (a benchmark,
not a test): the bare ``HouseEnv``, ``gymnasium.make`` (its wrappers) and
``gymnasium.make_vec`` in ``sync`` mode with 1 and 8 environments. A vector env
batches the info key by key, so what the info holds shows here.

    python benches/vector_env.py [--seconds 3] [--seed 0] [--tuple-info] [--policy FILE] [--layout FILE]

``--tuple-info`` measures an env whose info is the situation's dict (cells as
``(x, y)`` tuples, ``ball`` ``None`` when held, ``outcome`` a name or ``None``, which
vector envs batch into object arrays) with everything else the installed env's: the
comparison of the two info layouts on one machine at one time. ``--policy FILE`` adds
the vector cases again with a policy file's moves, ``envs.step(policy.act(obs))``,
instead of random actions: the cost of running a trained policy in the env.
``--layout FILE`` steps that house instead of the default one (the env's
``house=``; a house past every table, such as ``flat-60x40.toml``, too).

Prints the machine's load average (other work slows every figure), then one line per
case: env-steps a second and microseconds an env-step.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any, SupportsInt

import gymnasium as gym
import numpy as np

import househelper as hh

#: ``househelper/House-v0`` with the tuple info.
TUPLE_INFO_ID = "househelper-bench/TupleInfo-v0"

#: Steps between two looks at the clock.
CHUNK = 1000


class TupleInfoEnv(hh.HouseEnv):
    """``HouseEnv`` with the tuple info: ``dict(situation)`` (``(x, y)`` tuples,
    ``ball`` ``None`` when held), ``steps`` and the outcome's name or ``None``."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        state, _ = super().reset(seed=seed, options=options)
        return state, self._tuple_info(None)

    def step(self, action: SupportsInt) -> tuple[int, float, bool, bool, dict[str, Any]]:
        state, reward, terminated, truncated, outcome = self._sim.step(int(action))
        self._running = not (terminated or truncated)
        return state, reward, terminated, truncated, self._tuple_info(outcome)

    def _tuple_info(self, outcome: str | None) -> dict[str, Any]:
        info: dict[str, Any] = dict(self._sim.situation())
        info["steps"] = self._sim.steps
        info["outcome"] = outcome
        return info


def timed(seconds: float, run: Callable[[int], int]) -> float:
    """Env-steps a second of ``run(chunk)`` (which returns the env-steps it took),
    repeated for at least ``seconds``, after a short warm-up."""
    run(CHUNK)
    steps = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        steps += run(CHUNK)
    return steps / elapsed


def single(env: gym.Env[int, int], seed: int) -> Callable[[int], int]:
    """Random actions in one environment, resetting it when an episode ends."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)

    def run(n: int) -> int:
        for a in rng.integers(0, 4, size=n).tolist():
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return n

    return run


def vector(env_id: str, num_envs: int, seed: int, **kwargs: Any) -> Callable[[int], int]:
    """Random actions in ``make_vec(..., vectorization_mode="sync")``, which resets
    ended environments itself; ``kwargs`` go to each env."""
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync", **kwargs)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)

    def run(n: int) -> int:
        calls = max(1, n // num_envs)
        actions = rng.integers(0, 4, size=(calls, num_envs))
        for a in actions:
            envs.step(a)
        return calls * num_envs

    return run


def vector_policy(env_id: str, num_envs: int, seed: int, policy: hh.Policy) -> Callable[[int], int]:
    """``policy.act(obs)`` in ``make_vec(..., vectorization_mode="sync")``."""
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync")
    obs, _ = envs.reset(seed=seed)

    def run(n: int) -> int:
        nonlocal obs
        calls = max(1, n // num_envs)
        for _ in range(calls):
            obs, _, _, _, _ = envs.step(policy.act(obs))
        return calls * num_envs

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="seconds a case (default 3)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tuple-info", action="store_true", help="the tuple info (tuples, None, names)")
    parser.add_argument("--policy", help="a policy file of the default house: also step the vector envs with its moves")
    parser.add_argument("--layout", help="a layout file: step that house instead of the default one")
    args = parser.parse_args()
    kw: dict[str, Any] = {} if args.layout is None else {"house": args.layout}
    env_id, bare = hh.ENV_ID, hh.HouseEnv
    if args.tuple_info:
        # Registered as househelper/House-v0 is, so that only the info differs.
        gym.register(id=TUPLE_INFO_ID, entry_point=lambda **kw: TupleInfoEnv(**kw), max_episode_steps=100)
        env_id, bare = TUPLE_INFO_ID, TupleInfoEnv
    cases: list[tuple[str, Callable[[], Callable[[int], int]]]] = [
        ("HouseEnv() (bare)", lambda: single(bare(**kw), args.seed)),
        ("gym.make", lambda: single(gym.make(env_id, **kw), args.seed)),
        ("make_vec sync, 1 env", lambda: vector(env_id, 1, args.seed, **kw)),
        ("make_vec sync, 8 envs", lambda: vector(env_id, 8, args.seed, **kw)),
    ]
    if args.policy:
        policy = hh.Policy.load(args.policy)
        cases += [
            ("make_vec 1 env, act(obs)", lambda: vector_policy(env_id, 1, args.seed, policy)),
            ("make_vec 8 envs, act(obs)", lambda: vector_policy(env_id, 8, args.seed, policy)),
        ]
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    house = args.layout or "the default house"
    print(f"{house}; info: {'tuple info (--tuple-info)' if args.tuple_info else 'as installed'}; load average {load}")
    print(f"{'case':<26} {'env-steps/s':>12} {'us/env-step':>12}")
    for name, make in cases:
        rate = timed(args.seconds, make())
        print(f"{name:<26} {rate:>12,.0f} {1e6 / rate:>12.2f}")


if __name__ == "__main__":
    main()
