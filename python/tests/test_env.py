"""The Gymnasium environment against the Gymnasium API and against the CLI.

The CLI (``peristalsis simulate``) is found at $PERISTALSIS_BIN, else target/release/peristalsis;
without it the CLI comparisons skip, unless PERISTALSIS_REQUIRE_TOOLS=1 (scripts/python-check.sh).
"""

import json
import os
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import peristalsis_gym
from peristalsis_gym import (
    HUMAN_WINDOW,
    BlowUpError,
    OesophagusEnv,
    Plant,
    Tracker,
    window_index,
    window_notation,
)

REPO = Path(__file__).resolve().parents[2]
#: `peristalsis simulate --json` with the human window on the default scene (README, MODEL.md).
HUMAN_FINAL_DZ = 9.404182018623072


def cli() -> Path:
    path = Path(os.environ.get("PERISTALSIS_BIN", REPO / "target" / "release" / "peristalsis"))
    if not path.is_file():
        if os.environ.get("PERISTALSIS_REQUIRE_TOOLS") == "1":
            pytest.fail(f"the CLI is missing at {path}: cargo build --release -p hil --bin peristalsis")
        pytest.skip(f"no CLI at {path} (set PERISTALSIS_BIN)")
    return path


def simulate(*args: str) -> dict:
    out = subprocess.run([str(cli()), "simulate", "--json", *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def run_episode(env, actions):
    """Steps `actions` (an iterable, or a function of the step) from a reset; returns rewards, info."""
    env.reset(seed=0)
    rewards, info, truncated = [], {}, False
    for action in actions:
        assert not truncated
        _, reward, terminated, truncated, info = env.step(action)
        assert not terminated
        rewards.append(reward)
    assert truncated
    return rewards, info


def test_the_gymnasium_checker_passes_for_both_observations():
    check_env(OesophagusEnv(), skip_render_check=True)
    check_env(OesophagusEnv(observation="word"), skip_render_check=True)
    env = gym.make("peristalsis_gym/Oesophagus-v0")
    check_env(env.unwrapped)  # with the render check: every declared render mode
    check_env(gym.make("peristalsis_gym/Oesophagus-v0", render_mode="rgb_array").unwrapped)


def test_window_bit_order_is_the_controllers():
    # Bit d is a(i-2+d): the paper's [1 1 0 0 0] is 0b00011, and 0b11000 is [0 0 0 1 1].
    assert window_index("11000") == HUMAN_WINDOW == 0b00011
    assert window_notation(0b11000) == "00011"
    assert window_notation(0b00100) == "00100"
    with pytest.raises(ValueError, match="window = 32: must be 0 to 31"):
        Plant().step(32)


def test_the_human_window_reproduces_simulate():
    env = OesophagusEnv()
    rewards, info = run_episode(env, [HUMAN_WINDOW] * env.plant.steps)
    assert len(rewards) == 400
    assert abs(info["distance"] - HUMAN_FINAL_DZ) <= 1e-12
    assert env.plant.distance == info["distance"] and env.plant.steps_done == 400
    assert abs(sum(rewards) - HUMAN_FINAL_DZ) <= 1e-12
    assert abs(simulate("--policy", "human")["final_dz"] - info["distance"]) <= 1e-12
    # The wrong bit order, [0 0 0 1 1], does not propel the bolus like the human window.
    rewards, info = run_episode(env, [0b11000] * env.plant.steps)
    assert abs(info["distance"] - HUMAN_FINAL_DZ) > 1.0


def test_every_bolus_and_bead_crosses_the_door():
    """A scene of several boluses: `bolus_dz` per bolus and every bead, as the CLI reports them."""
    scene = REPO / "plant" / "scenes" / "two-boluses.toml"
    plant = Plant(str(scene))
    beads = plant.beads
    assert [b[0] for b in beads] == [0, 1, 1, 1]
    assert [b[1] for b in beads] == [2.5, 2.0, 2.0, 2.0]
    for _ in range(plant.steps):
        plant.step(HUMAN_WINDOW)
    each = plant.bolus_dz
    assert len(each) == 2 and all(dz > 0.5 for dz in each), each
    assert abs(plant.distance - sum(each) / 2) <= 1e-9
    report = simulate("--scene", str(scene), "--policy", "human")
    assert report["bolus_dz"] == pytest.approx(each, abs=1e-12)
    assert abs(Plant().bolus_dz[0]) == 0.0


def test_a_seeded_random_agent_matches_the_cli_replay(tmp_path):
    env = OesophagusEnv()
    env.action_space.seed(2026)
    actions = [int(env.action_space.sample()) for _ in range(env.plant.steps)]
    rewards, info = run_episode(env, actions)
    replay = tmp_path / "actions.txt"
    replay.write_text("# a seeded random agent\n" + "".join(window_notation(a) + "\n" for a in actions))
    report = simulate("--policy", f"windows:{replay}")
    assert report["steps"] == len(actions)
    assert abs(report["final_dz"] - info["distance"]) <= 1e-12, (report["final_dz"], info["distance"])
    assert abs(report["final_dz"] - sum(rewards)) <= 1e-12
    # The check can fail: one changed action moves the bolus differently.
    actions[0] ^= 0b00100
    changed, _ = run_episode(env, actions)
    assert sum(changed) != sum(rewards)


def replay_fails(path):
    out = subprocess.run([str(cli()), "simulate", "--policy", f"windows:{path}"], capture_output=True, text=True)
    assert out.returncode != 0 and "panicked" not in out.stderr, out.stderr
    return out


def test_bad_replays_are_refused_naming_the_line(tmp_path):
    replay = tmp_path / "bad.txt"
    replay.write_text("11000\n1102\n")
    out = replay_fails(replay)
    assert "line 2: `1102`" in out.stderr, out.stderr
    replay.write_text("11000\n" * 399)
    out = replay_fails(replay)
    assert "399 windows" in out.stderr and "steps = 400" in out.stderr, out.stderr
    assert "larger than" in replay_fails("/dev/zero").stderr
    assert "No such file" in replay_fails(tmp_path / "missing.txt").stderr


def test_info_says_the_firing_ring_and_its_dwell():
    env = OesophagusEnv()
    obs, info = env.reset()
    assert obs == 10 and info["firing_ring"] == 10 and info["dwell"] == 1
    assert info["distance"] == 0.0
    dwells = [(info["firing_ring"], info["dwell"])]
    for _ in range(20):
        ring = info["firing_ring"]
        obs, _, _, _, info = env.step(HUMAN_WINDOW)
        assert obs == (env.rings if info["firing_ring"] is None else info["firing_ring"])
        # [1 1 0 0 0] contracts the two rings behind the ring that fired, wrapping round.
        behind = 0 if ring is None else (1 << ((ring - 2) % 20)) | (1 << ((ring - 1) % 20))
        assert info["actuator_word"] == behind and info["window"] == "11000"
        dwells.append((info["firing_ring"], info["dwell"]))
    for (ring_a, dwell_a), (ring_b, dwell_b) in zip(dwells, dwells[1:]):
        if ring_b is None:
            assert dwell_b == 0
        else:
            assert dwell_b == (dwell_a + 1 if ring_b == ring_a else 1)
    assert max(d for _, d in dwells) > 1
    word_env = OesophagusEnv(observation="word")
    obs, _ = word_env.reset()
    assert obs.dtype == np.int8 and list(np.flatnonzero(obs)) == [10]


def test_reset_options_move_the_start_and_change_the_scene(tmp_path):
    env = OesophagusEnv()
    _, info = env.reset(options={"bolus_z0": 4.05})
    assert info["bolus_z"] == pytest.approx(4.05)
    rewards = run_episode_from_reset(env, {"bolus_z0": 4.05})
    # MODEL.md: from z0 = 4.05 the human window stalls (dz about -0.02).
    assert abs(sum(rewards)) < 0.1
    # Options apply to one episode: a plain reset is the constructor's scene again.
    _, info = env.reset()
    assert info["bolus_z"] == pytest.approx(4.2)
    rewards = run_episode_from_reset(env, {"scene": {"steps": 10, "f_c": 30}})
    assert len(rewards) == 10
    scene = tmp_path / "short.toml"
    scene.write_text("steps = 7\n")
    rewards = run_episode_from_reset(env, {"scene": str(scene)})
    assert len(rewards) == 7
    assert OesophagusEnv(scene={"steps": 5}).plant.steps == 5


def run_episode_from_reset(env, options):
    env.reset(options=options)
    rewards, truncated = [], False
    while not truncated:
        _, reward, terminated, truncated, _ = env.step(HUMAN_WINDOW)
        assert not terminated
        rewards.append(reward)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(HUMAN_WINDOW)
    return rewards


def test_bad_input_is_a_clear_error():
    env = OesophagusEnv()
    with pytest.raises(ValueError, match="`bolus_z0`.*\\[0, length\\)"):
        env.reset(options={"bolus_z0": 9.0})
    with pytest.raises(ValueError, match="unknown scene key `springs`"):
        env.reset(options={"scene": {"springs": 3}})
    with pytest.raises(ValueError, match="`rings` = 10: must stay 20"):
        env.reset(options={"scene": {"rings": 10}})
    with pytest.raises(ValueError, match="the options are scene, bolus_z0"):
        env.reset(options={"z0": 1.0})
    with pytest.raises(ValueError, match="scene file"):
        OesophagusEnv(scene="/nonexistent/scene.toml")
    with pytest.raises(ValueError, match="observation"):
        OesophagusEnv(observation="pixels")
    env.reset()
    with pytest.raises(ValueError, match="action = 40"):
        env.step(40)
    with pytest.raises(ValueError, match="actuator = .*: must be 0 to 2\\*\\*20 - 1"):
        env.plant.step_actuator(1 << 20)


def test_a_blow_up_is_an_exception_not_a_crash():
    plant = Plant(None, ["unsafe_step=allow", "dt=2.0", "steps=50"])
    with pytest.raises(BlowUpError):
        for _ in range(50):
            plant.step_actuator(0xFFFFF)
    assert issubclass(BlowUpError, RuntimeError)
    assert peristalsis_gym.SCENE_KEYS[0] == "rings"


@pytest.mark.parametrize("sensor", ["side", "firing"])
def test_firing_ring_is_the_rust_ring_at_every_step(sensor):
    # A human-window episode from bolus_z0 = 4.3: on a side scene the bolus sits ahead of the
    # firing ring's centre on many steps, which set that ring's ahead bit (its own plane); the
    # fire plane keeps the one firing ring's bit.
    env = OesophagusEnv(scene={"sensor": sensor})
    obs, info = env.reset(options={"bolus_z0": 4.3})
    ahead = 0
    for step in range(env.plant.steps + 1):
        ring = env.plant.firing_ring()
        word = info["sensor_word"]
        assert info["firing_ring"] == ring, (step, word)
        assert obs == (env.rings if ring is None else ring), (step, word)
        assert word == (0 if ring is None else 1 << ring), (step, word)
        assert info["ahead_word"] & ~word == 0, "an ahead bit only with its fire bit"
        ahead += info["ahead_word"] != 0
        if step < env.plant.steps:
            obs, _, _, _, info = env.step(HUMAN_WINDOW)
    if sensor == "side":
        assert ahead > 0, ahead
    else:
        assert ahead == 0


def test_several_rings_fire_under_threshold_sensing():
    # A wide bolus under "threshold" fires neighbouring rings together: the "word" observation
    # and the sensor word hold them all; the "ring" observation (the paper's space) reads "none".
    env = OesophagusEnv(scene={"sensing": "threshold", "bolus_diameter": 3.0}, observation="word")
    obs, info = env.reset()
    most = 0
    for _ in range(env.plant.steps):
        rings = env.plant.firing_rings()
        assert info["sensor_word"] == sum(1 << r for r in rings)
        assert [k for k in range(env.rings) if obs[k]] == rings
        if len(rings) > 1:
            assert info["firing_ring"] is None
        most = max(most, len(rings))
        obs, _, _, _, info = env.step(HUMAN_WINDOW)
    assert most >= 2, most
    # A tube past 32 rings: words are Python ints of any width.
    wide = Plant(None, ["rings=100", "length=40", "bolus_z0=20.2"])
    assert wide.sense() == 1 << 50 and wide.firing_rings() == [50]
    _, _, actuator = wide.step(HUMAN_WINDOW)
    assert actuator == (1 << 48) | (1 << 49)
    wide.step_actuator((1 << 99) | 1)
    with pytest.raises(ValueError, match="actuator = .*: must be 0 to 2\\*\\*100 - 1"):
        wide.step_actuator(1 << 100)


def test_the_tracker_gives_the_controllers_rows():
    # Rows of the default learner's space (shared by side, edges [32]) on a side episode, against
    # the definition: bucket = edges <= dwell, + buckets when the firing ring's ahead bit is set.
    env = OesophagusEnv(scene={"sensor": "side"})
    edges = [2, 8, 32]
    tracker = Tracker(env.rings, "shared_side", edges)
    assert tracker.rows == 9 and tracker.none_row == 8
    assert tracker.labels[:2] == ["dwell 1 behind", "dwell 2-7 behind"] and tracker.names[-1] == "none"
    _, info = env.reset(options={"bolus_z0": 4.3})
    seen = set()
    for _ in range(env.plant.steps):
        word, dwell = info["sensor_word"], info["dwell"]
        row = tracker.observe(word, info["ahead_word"])
        assert (tracker.ring, tracker.dwell) == (info["firing_ring"], dwell)
        if info["firing_ring"] is None:
            assert row == tracker.none_row
        else:
            bucket = sum(edge <= dwell for edge in edges)
            assert row == bucket + (len(edges) + 1 if info["ahead_word"] else 0)
        seen.add(row)
        _, _, _, _, info = env.step(HUMAN_WINDOW)
    assert len(seen) > 2
    paper = Tracker(20)
    assert paper.rows == 21 and paper.observe(1 << 7) == 7 and paper.observe(0) == 20
    assert paper.observe(1 << 25) == 20 and paper.ring is None, "a ring beyond the tube reads as none"
    assert paper.observe(0b11 << 4) == 20, "two firing rings read as none"
    assert paper.observe(1 << 7, 1 << 3) == 20, "an ahead bit without its fire bit reads as none"
    with pytest.raises(ValueError, match="must be one of paper"):
        Tracker(20, "pixels")
    with pytest.raises(ValueError, match="no shared_side state space on 2 rings"):
        Tracker(2, "shared_side")


def _start(env, **reset):
    """The bolus's start and the first observation of a reset."""
    observation, info = env.reset(**reset)
    return info["bolus_z"], observation


def test_seeding_rules_same_seed_same_episode_different_seeds_different_starts():
    # Gymnasium's rules: a seed fixes the episode; different seeds draw different starts; the
    # resets after reset(seed=s) follow from s. `random_start` draws the bolus on the whole tube.
    a, b = OesophagusEnv(random_start=True), OesophagusEnv(random_start=True)
    assert _start(a, seed=3) == _start(b, seed=3)
    starts = {_start(a, seed=s)[0] for s in range(8)}
    assert len(starts) == 8, starts
    assert all(0.0 <= z <= 8.0 for z in starts), starts
    a.reset(seed=11)
    b.reset(seed=11)
    follow_a, follow_b = [_start(a)[0] for _ in range(3)], [_start(b)[0] for _ in range(3)]
    assert follow_a == follow_b and len(set(follow_a)) == 3, (follow_a, follow_b)
    # The same seed gives the same whole episode, step by step.
    def episode(env, seed):
        env.reset(seed=seed)
        env.action_space.seed(seed)
        return [env.step(env.action_space.sample())[1] for _ in range(50)]
    assert episode(a, 5) == episode(b, 5)
    assert episode(a, 5) != episode(a, 6)


def test_a_fixed_scene_starts_the_same_whatever_the_seed_and_a_family_file_draws():
    fixed = OesophagusEnv()
    assert len({_start(fixed, seed=s)[0] for s in range(4)}) == 1
    # A scene file's [family] table is drawn from (faulty.toml: random starts and faults).
    family = OesophagusEnv(scene=REPO / "plant" / "scenes" / "faulty.toml")
    assert len({_start(family, seed=s)[0] for s in range(4)}) == 4
    # A key given a value is not drawn.
    pinned = OesophagusEnv(scene={"bolus_z0": 4.3}, random_start=True)
    assert {_start(pinned, seed=s)[0] for s in range(3)} == {4.3}


def _columns(image, colour):
    """The columns of ``image`` holding a pixel of ``colour``."""
    return set(np.flatnonzero(np.all(image == colour, axis=2).any(axis=0)))


def test_the_rgb_array_shows_the_bolus_where_it_is_and_the_contracting_rings_red():
    from peristalsis_gym import render

    env = OesophagusEnv(render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] > 0
    assert OesophagusEnv().render() is None
    env.reset(options={"bolus_z0": 2.0})
    scale, height, width, _ = render.frame(env.plant)
    image = env.render()
    assert image.shape == (height, width, 3) == (205, 512, 3) and image.dtype == np.uint8
    assert not _columns(image, render.CONTRACTING), "nothing contracts before the first step"
    for _ in range(25):
        env.step(HUMAN_WINDOW)
        image = env.render()
        # The bolus: amber pixels centred on its z (wrapped), as wide as its diameter.
        bolus = _columns(image, render.BOLUS)
        z = env.plant.bolus_z % 8.0
        assert abs((min(bolus) + max(bolus)) / 2 - z * scale) <= 2.0, (sorted(bolus), z)
        assert abs(max(bolus) - min(bolus) + 1 - 2.5 * scale) <= 3.0
        # Contracting rings: red particles within their rings' spans, and every one of them shown.
        contracting = env.plant.contracting
        red = _columns(image, render.CONTRACTING)
        spans = [range(int(k * 0.4 * scale) - 2, int((k + 1) * 0.4 * scale) + 2) for k in contracting]
        assert contracting and red and all(any(c in s for s in spans) for c in red), (contracting, red)
        assert all(red & set(s) for s in spans), (contracting, sorted(red))
    # The tube's wall: dark particles at x = +-R (rows 0.6 and 2.6 radii down) away from the bolus,
    # bulged out to hold it (the 2.5-wide bolus) over it.
    dark = np.all(image == render.PARTICLE, axis=2)
    far = int(((env.plant.bolus_z % 8.0) + 4.0) % 8.0 * scale)
    rows = np.flatnonzero(dark[:, max(far - 20, 0) : far + 20].any(axis=1))
    assert abs(rows.min() - 0.6 * scale) <= 4 and abs(rows.max() - 2.6 * scale) <= 4, (rows.min(), rows.max())
    near = np.flatnonzero(dark[:, int(z * scale) - 14 : int(z * scale) + 14].any(axis=1))
    assert near.min() < rows.min() - 10 and near.max() > rows.max() + 10, (near.min(), near.max())
