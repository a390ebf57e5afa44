"""The baselines' table (docs/learning.md): per learner and observation, the IQM of the test
ratio over seeds with a 95% percentile bootstrap interval, the propelled share, the training
wall time; the tabular learner's from train's --json output, on the same test set (checked: its
human mean dz must be the exported set's, or this exits non-zero).

usage: python table.py OUT_DIR (as run.sh writes it)
"""

from __future__ import annotations

import glob
import json
import os
import sys

import numpy as np


def iqm(xs: list[float]) -> float:
    """The interquartile mean (the middle half of the sorted sample, ends weighted as rliable)."""
    xs = np.sort(np.asarray(xs, dtype=float))
    n = len(xs)
    lo, hi = n / 4, 3 * n / 4
    weights = np.clip(np.minimum(np.arange(1, n + 1), hi) - np.maximum(np.arange(n), lo), 0, None)
    return float(np.sum(weights * xs) / np.sum(weights))


def interval(xs: list[float], resamples: int = 2000) -> tuple[float, float]:
    rng = np.random.default_rng(0)
    xs = np.asarray(xs, dtype=float)
    draws = [iqm(rng.choice(xs, len(xs))) for _ in range(resamples)]
    return float(np.percentile(draws, 2.5)), float(np.percentile(draws, 97.5))


def read(path: str) -> dict:
    with open(path, encoding="utf-8") as f:
        return json.loads(f.read(1 << 22))


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit("usage: table.py OUT_DIR")
    out = sys.argv[1]
    test = read(os.path.join(out, "test.json"))
    human_mean = float(np.mean([e["human_dz"] for e in test["episodes"]]))
    rows: dict[tuple[str, str], list[dict]] = {}
    for path in sorted(glob.glob(os.path.join(out, "*-seed-*.json"))):
        name = os.path.basename(path)
        if name.startswith("tabular-"):
            continue
        r = read(path)
        label = r["algo"] if r.get("seconds_budget") is None else f"{r['algo']} ({r['seconds_budget']:g} s)"
        rows.setdefault((label, r["obs"]), []).append(
            {"ratio": r["ratio"], "share": r["propelled_share"], "wall": r["train_wall_s"],
             "episodes": r["steps"] // 400}
        )
    for path in sorted(glob.glob(os.path.join(out, "tabular-seed-*.stdout"))):
        r = read(path)
        shipped = r["test"]["shipped"]
        if abs(shipped["human_mean_dz"] - human_mean) > 1e-12 * max(1.0, abs(human_mean)):
            sys.exit(f"{path}: the tabular run's test set is not the exported one (human mean dz "
                     f"{shipped['human_mean_dz']!r} against {human_mean!r})")
        rows.setdefault(("tabular (train)", "state"), []).append(
            {"ratio": shipped["ratio"], "share": shipped["propelled_share"], "wall": r["train_seconds"],
             "episodes": r["settings"]["episodes"]}
        )
    print("| learner | observation | episodes | seeds | IQM ratio [95% CI] | propelled share (min-max) | training wall s (median) |")
    print("|---|---|---|---|---|---|---|")
    for (algo, obs), runs in sorted(rows.items()):
        ratios = [r["ratio"] for r in runs]
        lo, hi = interval(ratios)
        shares = [r["share"] for r in runs]
        episodes = sorted({r["episodes"] for r in runs})
        print(f"| {algo} | {obs} | {','.join(map(str, episodes))} | {len(runs)} | {iqm(ratios):.3f} [{lo:.3f}, {hi:.3f}] | "
              f"{min(shares):.3f}-{max(shares):.3f} | {float(np.median([r['wall'] for r in runs])):.2f} |")


if __name__ == "__main__":
    main()
