"""Steps per second through the vector env's ``step`` against the Rust plant's own loop.

    taskset -c 0 python python/examples/vec_speed.py                 # one core, threads=1
    taskset -c 0,1 python python/examples/vec_speed.py --threads 2   # two cores, rayon's pool of 2

The Rust figure is ``peristalsis simulate --repeat R --json`` (the human window; episode_seconds /
steps per step), run under the same affinity ($PERISTALSIS_BIN, else target/release/peristalsis).
The Python figure: ``OesophagusVecEnv(N).step`` with the actions one fixed array (the human window;
autoresets included), sub-env steps per second = N * vector steps per second. Rounds alternate the
two and the best of each is kept (a shared machine's load only slows a run), by the wall clock and
by CPU time (user + system: a descheduled process is not charged; simulate's includes its start).
"""

import argparse
import json
import os
import resource
import subprocess
import time
from pathlib import Path

import numpy as np

from peristalsis_gym import HUMAN_WINDOW, OesophagusEnv, OesophagusVecEnv

REPO = Path(__file__).resolve().parents[2]


def rust_steps_per_second(repeat: int) -> tuple[float, float]:
    """(by simulate's own wall clock, by its CPU time: user + system, the process's start included)."""
    cli = os.environ.get("PERISTALSIS_BIN", str(REPO / "target" / "release" / "peristalsis"))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([cli, "simulate", "--json", "--repeat", str(repeat)], check=True, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    report = json.loads(out.stdout)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return report["steps"] / report["episode_seconds"], report["steps"] * repeat / cpu


def vec_steps_per_second(env: OesophagusVecEnv, steps: int) -> tuple[float, float]:
    """(by the wall clock, by this process's CPU time: every thread's)."""
    actions = np.full(env.num_envs, HUMAN_WINDOW, dtype=np.int64)
    env.reset(seed=0)
    clock, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        env.step(actions)
    wall, cpu = time.perf_counter() - clock, time.process_time() - cpu
    return env.num_envs * steps / wall, env.num_envs * steps / cpu


def single_steps_per_second(steps: int) -> float:
    env = OesophagusEnv()
    env.reset(seed=0)
    clock = time.perf_counter()
    for _ in range(steps):
        _, _, _, truncated, _ = env.step(HUMAN_WINDOW)
        if truncated:
            env.reset()
    return steps / (time.perf_counter() - clock)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=800, help="vector steps per round")
    args = parser.parse_args()
    env = OesophagusVecEnv(args.num_envs, threads=args.threads)
    repeat = max(1, args.num_envs * args.steps // 400)
    rust, vec, single = [], [], []
    for _ in range(args.rounds):
        rust.append(rust_steps_per_second(repeat))
        vec.append(vec_steps_per_second(env, args.steps))
        single.append(single_steps_per_second(args.steps))
    best = {
        "rust_wall": max(r[0] for r in rust),
        "rust_cpu": max(r[1] for r in rust),
        "vec_wall": max(v[0] for v in vec),
        "vec_cpu": max(v[1] for v in vec),
    }
    print(
        json.dumps(
            {
                "num_envs": args.num_envs,
                "threads": env.threads,
                "cpus": sorted(os.sched_getaffinity(0)),
                "load_average": os.getloadavg()[0],
                "rust_simulate_steps_per_s": {"wall": round(best["rust_wall"]), "cpu": round(best["rust_cpu"])},
                "vec_env_steps_per_s": {"wall": round(best["vec_wall"]), "cpu": round(best["vec_cpu"])},
                "single_env_steps_per_s": round(max(single)),
                "vec_over_rust": {
                    "wall": round(best["vec_wall"] / best["rust_wall"], 3),
                    "cpu": round(best["vec_cpu"] / best["rust_cpu"], 3),
                },
                "single_over_rust_wall": round(max(single) / best["rust_wall"], 3),
                "rounds_wall": {"rust": [round(r[0]) for r in rust], "vec": [round(v[0]) for v in vec]},
            },
        )
    )


if __name__ == "__main__":
    main()
