#!/usr/bin/env bash
# The deep-RL baselines of issue 24 (docs/learning.md, "Baselines"): Stable-Baselines3 PPO and
# DQN on peristalsis_gym, scored on train's own test set, and the tabular learner at the same
# number of episodes beside them. Not part of the tests (hours at the issue's 10000 episodes).
#
# usage: VENV=DIR [EPISODES=10000] [SEEDS="1 2 3"] [ALGOS="ppo dqn"] [OBS="ring state word"]
#        [SECONDS_BUDGET=S] bash scripts/baselines/run.sh OUT_DIR
# SECONDS_BUDGET: the deep learners stop after S seconds of training (equal wall time; give
# the tabular run's train_seconds), EPISODES their cap; their files end in -time.json.
# VENV holds requirements.txt and the peristalsis_gym wheel (pip install -r requirements.txt
# target/wheels/peristalsis_gym-*.whl). Every run writes OUT_DIR/ALGO-OBS-seed-N.json; the
# tabular runs OUT_DIR/tabular/seed-N; table.py prints the table.
set -euo pipefail
out=${1:?usage: run.sh OUT_DIR}
: "${VENV:?VENV=DIR: a venv with scripts/baselines/requirements.txt and the wheel}"
EPISODES=${EPISODES:-10000}
SEEDS=${SEEDS:-"1 2 3"}
ALGOS=${ALGOS:-"ppo dqn"}
OBS=${OBS:-"ring state word"}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
mkdir -p "$out"
cargo build --release -q -p hil --example episode_set --bin peristalsis --manifest-path "$root/Cargo.toml"
"$root/target/release/examples/episode_set" test 64 > "$out/test.json.tmp" && mv "$out/test.json.tmp" "$out/test.json"
for seed in $SEEDS; do
    # Its training time is train's own `train_seconds` (the learning loop, not the set-up).
    if [ -z "${SECONDS_BUDGET:-}" ]; then
        "$root/target/release/peristalsis" train --episodes "$EPISODES" --seed "$seed" --json \
            --out "$out/tabular/seed-$seed" > "$out/tabular-seed-$seed.stdout"
    fi
    for algo in $ALGOS; do
        for obs in $OBS; do
            budget=() name="$algo-$obs-seed-$seed"
            if [ -n "${SECONDS_BUDGET:-}" ]; then budget=(--seconds "$SECONDS_BUDGET") name="$name-time"; fi
            "$VENV/bin/python" "$here/baselines.py" --algo "$algo" --obs "$obs" --seed "$seed" \
                --episodes "$EPISODES" "${budget[@]}" --test "$out/test.json" --out "$out/$name.json"
        done
    done
done
"$VENV/bin/python" "$here/table.py" "$out"
