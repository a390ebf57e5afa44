"""Deep-RL baselines (issue 24, item 4): Stable-Baselines3 PPO and DQN on ``peristalsis_gym``,
scored on the very test episodes ``peristalsis train`` scores (exported from Rust by the
``episode_set`` example), so their ratio to the human window is the tabular learner's figure.

usage: python baselines.py --algo ppo|dqn --obs ring|state|word --seed N --episodes E
       --test test.json --out result.json

- ``ring``: the paper's state, the firing ring (``Discrete(rings + 1)``, one-hot to the network);
- ``state``: the default's state, the controller's own row of ``side:32`` (behind / ahead x dwell
  1-31 / 32+, and none: ``Discrete(5)``), read by the extension's ``Tracker`` from the side word;
- ``word``: the raw sensor word, every ring's firing bit and its ahead bit (``MultiBinary(2 rings)``).

Training draws random starts (the bolus anywhere on the tube, as ``train`` does) from the run's
seed; the test set is never trained on. The human window's dz on every test start is replayed in
Python first and must equal Rust's bit for bit, or the run stops (the two sides would not be
scoring the same episodes). The result (JSON) holds the test ratio (mean dz / mean human dz, as
``train`` reports it), the propelled share (dz >= 4.7), the wall time of training, and the
versions.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import gymnasium as gym
import numpy as np

import peristalsis_gym
from peristalsis_gym import OesophagusEnv
from peristalsis_gym._plant import Tracker

#: Control periods of an episode (the default scene's ``steps``).
STEPS = 400
#: The human window, [1 1 0 0 0] (bit d is a(i-2+d)).
HUMAN = 3
#: Axial travel counted as propelled (``hil::learn::eval::PROPELLED_DZ``).
PROPELLED_DZ = 4.7


class InfoObservation(gym.Wrapper):
    """An observation read from each step's info (the sensor word's fire and ahead planes)
    instead of the env's own: ``read(info)`` gives it, ``restart()`` runs at every reset."""

    def __init__(self, env: OesophagusEnv, space: gym.Space, read, restart=lambda: None):
        super().__init__(env)
        self.observation_space = space
        self._read, self._restart = read, restart

    def reset(self, **kwargs):
        self._restart()
        _, info = self.env.reset(**kwargs)
        return self._read(info), info

    def step(self, action):
        _, reward, terminated, truncated, info = self.env.step(action)
        return self._read(info), reward, terminated, truncated, info


def state_observation(env: OesophagusEnv) -> gym.Env:
    """The default's table row (``side:32``): the controller's ``Tracker`` over the fire and ahead
    planes, exactly the row the Rust table reads."""
    tracker = Tracker(env.rings, "shared_side", [32])
    read = lambda info: tracker.observe(info["sensor_word"], info["ahead_word"])  # noqa: E731
    return InfoObservation(env, gym.spaces.Discrete(5), read, tracker.reset)


def word_observation(env: OesophagusEnv) -> gym.Env:
    """The raw sensor word: fire plane and ahead plane, one bit per ring each."""
    rings = env.rings

    def read(info) -> np.ndarray:
        fire, ahead = info["sensor_word"], info["ahead_word"]
        bits = [(fire >> k) & 1 for k in range(rings)] + [(ahead >> k) & 1 for k in range(rings)]
        return np.array(bits, dtype=np.int8)

    return InfoObservation(env, gym.spaces.MultiBinary(2 * rings), read)


def make_env(obs: str, random_start: bool) -> gym.Env:
    """The env of an observation: the side sensor's scene (the ``state`` and ``word`` rows read
    its ahead plane; the paper's ring state is the same either way)."""
    env = OesophagusEnv(scene={"sensor": "side"}, observation="ring", random_start=random_start)
    if obs == "state":
        return state_observation(env)
    if obs == "word":
        return word_observation(env)
    return env


def rollout(env: gym.Env, z0: float, act) -> float:
    """One episode from ``bolus_z0 = z0``; returns the final dz (``info["distance"]``)."""
    obs, info = env.reset(options={"bolus_z0": z0})
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(act(obs))
        done = terminated or truncated
    return float(info["distance"])


def check_human(test: dict, obs: str) -> None:
    """The human window on every test start, replayed here, equals Rust's dz bit for bit."""
    env = make_env(obs, random_start=False)
    for i, episode in enumerate(test["episodes"]):
        dz = rollout(env, episode["bolus_z0"], lambda _obs: HUMAN)
        if dz != episode["human_dz"]:
            sys.exit(
                f"test episode {i} (bolus_z0 {episode['bolus_z0']!r}): the human window's dz is {dz!r} "
                f"here and {episode['human_dz']!r} in Rust: not the same episodes"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", choices=("ppo", "dqn"), required=True)
    parser.add_argument("--obs", choices=("ring", "state", "word"), required=True)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=10000, help="training episodes (x 400 steps)")
    parser.add_argument("--envs", type=int, default=8, help="envs stepped together (one network batch)")
    parser.add_argument(
        "--seconds", type=float, default=None, help="stop training after this much wall time (equal-time runs)"
    )
    parser.add_argument("--test", required=True, help="the test set, from the episode_set example")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes {args.episodes}: must be at least 1")
    if not 1 <= args.envs <= 256:
        parser.error(f"--envs {args.envs}: must be 1 to 256")
    if args.seconds is not None and not args.seconds > 0:
        parser.error(f"--seconds {args.seconds}: must be a positive number")

    import torch
    import stable_baselines3 as sb3

    torch.set_num_threads(1)
    with open(args.test, encoding="utf-8") as f:
        test = json.loads(f.read(1 << 20))
    check_human(test, args.obs)

    from stable_baselines3.common.env_util import make_vec_env

    # N envs in one process (SB3's DummyVecEnv): one forward pass per N steps; each env's starts
    # drawn from its own seed (SB3 seeds env i with seed + i).
    env = make_vec_env(lambda: make_env(args.obs, random_start=True), n_envs=args.envs, seed=args.seed)
    algo = {"ppo": sb3.PPO, "dqn": sb3.DQN}[args.algo]
    # PPO's rollout stays 2048 steps whatever N (SB3's default with one env).
    extra = {"n_steps": max(1, 2048 // args.envs)} if args.algo == "ppo" else {}
    model = algo("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0, **extra)
    from stable_baselines3.common.callbacks import BaseCallback

    class Deadline(BaseCallback):
        """Stops learning once ``--seconds`` of wall time have passed (checked every step)."""

        def _on_step(self) -> bool:
            return args.seconds is None or time.perf_counter() - started < args.seconds

    started = time.perf_counter()
    model.learn(total_timesteps=args.episodes * STEPS, callback=Deadline())
    wall = time.perf_counter() - started

    scorer = make_env(args.obs, random_start=False)
    dz = [
        rollout(scorer, e["bolus_z0"], lambda o: int(model.predict(o, deterministic=True)[0]))
        for e in test["episodes"]
    ]
    human = [e["human_dz"] for e in test["episodes"]]
    result = {
        "algo": args.algo,
        "obs": args.obs,
        "seed": args.seed,
        "episodes": args.episodes,
        "steps": int(model.num_timesteps),
        "seconds_budget": args.seconds,
        "envs": args.envs,
        "train_wall_s": wall,
        "test_seed": test["seed"],
        "test_episodes": len(dz),
        "ratio": float(np.mean(dz) / np.mean(human)),
        "propelled_share": float(np.mean([d >= PROPELLED_DZ for d in dz])),
        "worst_dz": float(min(dz)),
        "versions": {
            "stable_baselines3": sb3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
            "peristalsis_gym": getattr(peristalsis_gym, "__version__", "0.1.0"),
        },
    }
    tmp = args.out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(result, f, indent=2)
    os.replace(tmp, args.out)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
