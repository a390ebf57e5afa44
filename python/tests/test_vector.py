"""The vector environment against N single environments, Gymnasium's SyncVectorEnv and its rules."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import peristalsis_gym  # noqa: F401  (registers the ids)
from peristalsis_gym import HUMAN_WINDOW, OesophagusEnv, OesophagusVecEnv, VecPlant, Plant

REPO = Path(__file__).resolve().parents[2]
FAULTY = REPO / "plant" / "scenes" / "faulty.toml"
#: Info keys every reset and step has; a step adds actuator_word and window.
BASE_KEYS = ("firing_ring", "dwell", "sensor_word", "ahead_word", "bolus_z", "distance", "steps_done")


def single_trajectory(kwargs, seed, actions):
    """Sub-env i's trajectory by hand: OesophagusEnv(**kwargs) reset with seed + i, then NEXT_STEP
    autoreset (the step after a truncation resets instead, reward 0). A list of (obs, reward,
    terminated, truncated, info) per step, the reset first (reward None)."""
    env = OesophagusEnv(**kwargs)
    obs, info = env.reset(seed=seed)
    out, truncated = [(obs, None, False, False, info)], False
    for action in actions:
        if truncated:
            obs, info = env.reset()
            reward, terminated, truncated = 0.0, False, False
        else:
            obs, reward, terminated, truncated, info = env.step(int(action))
        out.append((obs, reward, terminated, truncated, info))
    return out


def assert_sub_env_is(vec_step, i, single, word):
    obs, reward, terminated, truncated, info = vec_step
    s_obs, s_reward, s_terminated, s_truncated, s_info = single
    if word:
        assert obs[i].dtype == s_obs.dtype and np.array_equal(obs[i], s_obs)
    else:
        assert obs[i] == s_obs
    if s_reward is not None:
        assert reward[i] == s_reward and reward[i].dtype == np.float64  # bit for bit
        assert terminated[i] == s_terminated and truncated[i] == s_truncated
    for key in BASE_KEYS:
        expected = s_info[key]
        if key == "firing_ring" and expected is None:
            expected = -1
        assert info[f"_{key}"][i] and info[key][i] == expected, (key, info[key][i], expected)
    stepped = "actuator_word" in s_info
    if s_reward is not None:
        assert info["_actuator_word"][i] == stepped and info["_window"][i] == stepped
        if stepped:
            assert info["actuator_word"][i] == s_info["actuator_word"]
            assert info["window"][i] == s_info["window"]


@pytest.mark.parametrize(
    "kwargs, threads",
    [
        ({"scene": {"steps": 25}, "random_start": True}, 1),
        ({"scene": "faulty-short", "observation": "word"}, 2),
        ({"scene": {"steps": 30, "sensor": "side", "sensing": "threshold"}, "observation": "word"}, 1),
    ],
)
def test_trajectories_equal_n_single_envs_bit_for_bit(kwargs, threads, tmp_path):
    # Short episodes so that autoresets (and, on faulty.toml's family, its draws) happen.
    n, seed, steps = 3, 7, 60
    actions = np.random.default_rng(5).integers(0, 32, size=(steps, n))
    if kwargs.get("scene") == "faulty-short":
        kwargs = dict(kwargs, scene=tmp_path / "faulty.toml")
        kwargs["scene"].write_text("steps = 25\n" + FAULTY.read_text())
        actions[:, 0] = HUMAN_WINDOW
    vec = OesophagusVecEnv(n, threads=threads, **kwargs)
    assert vec.threads == threads
    word = kwargs.get("observation") == "word"
    obs, info = vec.reset(seed=seed)
    trajectory = [(obs, None, None, None, info)]
    for a in actions:
        trajectory.append(vec.step(a))
    singles = [single_trajectory(kwargs, seed + i, actions[:, i]) for i in range(n)]
    truncations = 0
    for t, step in enumerate(trajectory):
        assert vec.observation_space.contains(step[0]), (t, step[0])
        for i in range(n):
            assert_sub_env_is(step, i, singles[i][t], word)
        if t:
            truncations += int(step[3].sum())
    assert truncations >= n, "the episodes were truncated, and autoreset"


class _ArrayInfo(gym.Wrapper):
    """The single env's info as the vector env gives it (firing ring None is -1)."""

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._info(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._info(info)

    @staticmethod
    def _info(info):
        info = dict(info)
        info["firing_ring"] = -1 if info["firing_ring"] is None else info["firing_ring"]
        return info


def test_it_steps_as_gymnasiums_sync_vector_env():
    # Gymnasium's own vectorisation of the single env: autoreset, seeding and info merging.
    kwargs, n = {"scene": {"steps": 20}, "random_start": True}, 4
    sync = gym.vector.SyncVectorEnv([lambda: _ArrayInfo(OesophagusEnv(**kwargs)) for _ in range(n)])
    vec = gym.make_vec("peristalsis_gym/Oesophagus-v0", n, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(vec, OesophagusVecEnv)
    assert vec.observation_space == sync.observation_space and vec.action_space == sync.action_space
    assert vec.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    sync.action_space.seed(3)
    for results in zip(vec.reset(seed=123), sync.reset(seed=123)):
        assert data_equivalence(*results, exact=True)
    for _ in range(45):
        action = sync.action_space.sample()
        mine, theirs = vec.step(action), sync.step(action)
        for a, b in zip(mine[:4], theirs[:4]):
            assert np.array_equal(a, b)
        for key, value in theirs[4].items():
            assert np.array_equal(mine[4][key], value), key
    # make_vec passes the options through.
    word = gym.make_vec("peristalsis_gym/Oesophagus-v0", 2, vectorization_mode="vector_entry_point", observation="word")
    assert word.observation_space.shape == (2, 20)


def _starts(vec, **reset):
    obs, info = vec.reset(**reset)
    return list(info["bolus_z"])


def test_seeding_is_sync_vector_envs_seed_seed_plus_one():
    n = 4
    a, b = OesophagusVecEnv(n, random_start=True), OesophagusVecEnv(n, random_start=True)
    starts = _starts(a, seed=3)
    assert starts == _starts(b, seed=3) and len(set(starts)) == n
    single = OesophagusEnv(random_start=True)
    assert starts == [single.reset(seed=3 + i)[1]["bolus_z"] for i in range(n)]
    assert _starts(a, seed=[3, 4, 5, 6]) == starts
    assert _starts(a, seed=[None, 4, None, 6])[1::2] == starts[1::2]
    # Resets after reset(seed=s) follow from s; an unseeded env draws its own.
    a.reset(seed=9)
    b.reset(seed=9)
    assert _starts(a) == _starts(b) != _starts(a, seed=9)
    assert _starts(OesophagusVecEnv(n, random_start=True)) != _starts(OesophagusVecEnv(n, random_start=True))
    assert len(set(_starts(OesophagusVecEnv(n), seed=1))) == 1, "a fixed scene starts alike"
    # reset_mask resets the masked sub-envs only (the others keep their episode and observation).
    obs, _ = a.reset(seed=20)
    a.step(np.full(n, HUMAN_WINDOW))
    mask = np.array([False, True, False, False])
    obs2, info = a.reset(seed=20, options={"reset_mask": mask})
    assert list(info["_bolus_z"]) == list(mask) and info["bolus_z"][1] == starts_of(20, n)[1]
    assert list(info["steps_done"][mask]) == [0] and a.vec_plant.arrays()[2][3].tolist() == [1, 0, 1, 1]


def starts_of(seed, n):
    return [OesophagusEnv(random_start=True).reset(seed=seed + i)[1]["bolus_z"] for i in range(n)]


def test_bad_input_is_a_clear_error_naming_the_argument():
    with pytest.raises(ValueError, match="num_envs = 0"):
        OesophagusVecEnv(0)
    with pytest.raises(ValueError, match="num_envs = 0"):
        VecPlant([])
    with pytest.raises(ValueError, match="observation = 'pixels'"):
        OesophagusVecEnv(2, observation="pixels")
    with pytest.raises(ValueError, match="`rings` = 10 \\(sub-env 1\\)"):
        VecPlant([Plant(), Plant(None, ["rings=10"])])
    vec = OesophagusVecEnv(3)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros(3, dtype=int))
    vec.reset()
    with pytest.raises(ValueError, match="actions: an array of shape \\(2,\\)"):
        vec.step([3, 3])
    with pytest.raises(ValueError, match="actions: .*dtype float64"):
        vec.step(np.full(3, 3.0))
    with pytest.raises(ValueError, match="actions\\[1\\] = 40: window = 40: must be 0 to 31"):
        vec.step([3, 40, 3])
    assert vec.vec_plant.arrays()[2][3].tolist() == [0, 0, 0], "a refused step steps no sub-env"
    with pytest.raises(ValueError, match="seed: a list of 2 seeds for num_envs = 3"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
    with pytest.raises(ValueError, match="the options are scene, bolus_z0"):
        vec.reset(options={"z0": 1.0})
    with pytest.raises(ValueError, match="`rings` = 10: must stay 20"):
        vec.reset(options={"scene": {"rings": 10}})
    with pytest.raises(ValueError, match="render_mode"):
        OesophagusVecEnv(2, render_mode="human")


def test_the_vector_env_renders_each_sub_env_as_the_single_env():
    vec = OesophagusVecEnv(2, random_start=True, render_mode="rgb_array")
    single = OesophagusEnv(random_start=True, render_mode="rgb_array")
    vec.reset(seed=4)
    single.reset(seed=5)
    for _ in range(3):
        vec.step(np.full(2, HUMAN_WINDOW))
        single.step(HUMAN_WINDOW)
    images = vec.render()
    assert len(images) == 2 and np.array_equal(images[1], single.render())


def test_a_tube_past_32_rings_is_refused_as_the_single_env_refuses_it():
    # The "ring" observation is the paper's state space, of at most 32 rings.
    scene = {"rings": 100, "length": 40, "bolus_z0": 20.2}
    for make in (OesophagusEnv, lambda **kw: OesophagusVecEnv(2, **kw)):
        with pytest.raises(ValueError, match="no paper state space on 100 rings"):
            make(scene=scene)
