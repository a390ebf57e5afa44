"""Tabular Q-learning on the Gymnasium environment, in plain Python (no RL library).

The state is the controller's shared dwell state: one row per dwell bucket for all rings (the
ring fired for 1, 2-7, 8-31 or 32+ steps), plus "no ring fires"; the tube is periodic, so which
ring fires does not matter. One-step Q, epsilon decaying linearly from 1 to 0 over 80% of the
episodes, alpha 0.1, gamma 0.99 (MODEL.md's best plain settings). Ends with one greedy episode
as a ratio to the human window [1 1 0 0 0].

    python examples/tabular_q.py --episodes 1000 --seed 1    # about 7 ms an episode

200 episodes, seed 1: the greedy table reaches 0.87 of the human window.
"""

import argparse

import numpy as np

from peristalsis_gym import HUMAN_WINDOW, WINDOWS, OesophagusEnv, window_notation

DWELL_EDGES = (2, 8, 32)
STATES = len(DWELL_EDGES) + 2  # dwell buckets + "none"


def state_of(info) -> int:
    if info["firing_ring"] is None:
        return STATES - 1
    return sum(info["dwell"] >= edge for edge in DWELL_EDGES)


def episode(env, choose, learn=None):
    _, info = env.reset()
    s, total, truncated = state_of(info), 0.0, False
    while not truncated:
        a = choose(s)
        _, r, _, truncated, info = env.step(a)
        s2 = state_of(info)
        if learn is not None:
            learn(s, a, r, s2)
        s, total = s2, total + r
    return total


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--alpha", type=float, default=0.1)
    parser.add_argument("--gamma", type=float, default=0.99)
    args = parser.parse_args()

    env = OesophagusEnv()
    rng = np.random.default_rng(args.seed)
    q = np.zeros((STATES, WINDOWS))
    epsilon = 1.0

    def choose(s):
        return int(rng.integers(WINDOWS)) if rng.random() < epsilon else int(np.argmax(q[s]))

    def learn(s, a, r, s2):
        q[s, a] += args.alpha * (r + args.gamma * q[s2].max() - q[s, a])

    decay = max(1, int(0.8 * args.episodes))
    window = max(1, args.episodes // 10)
    totals = []
    for k in range(args.episodes):
        epsilon = max(0.0, 1.0 - k / decay)
        totals.append(episode(env, choose, learn))
        if (k + 1) % window == 0:
            print(f"episode {k + 1:6d}  epsilon {epsilon:.2f}  mean dz {np.mean(totals[-window:]):8.4f}")

    greedy = episode(env, lambda s: int(np.argmax(q[s])))
    human = episode(env, lambda s: HUMAN_WINDOW)
    bounds = zip((1,) + DWELL_EDGES, DWELL_EDGES)
    names = [f"dwell {lo}" if hi == lo + 1 else f"dwell {lo}-{hi - 1}" for lo, hi in bounds]
    names += [f"dwell {DWELL_EDGES[-1]}+", "none"]
    for name, row in zip(names, q):
        print(f"{name:12s} -> [{' '.join(window_notation(int(np.argmax(row))))}]")
    print(f"greedy dz {greedy:.6f}, human dz {human:.6f}, ratio {greedy / human:.4f}")


if __name__ == "__main__":
    main()
