"""``OesophagusVecEnv``: N oesophagi stepped in one call, a ``gymnasium.vector.VectorEnv``.

The plants live in the extension's ``VecPlant`` (one slot per sub-env: its plant and the
controller's ``Tracker``); a step takes the N actions as one array and returns numpy arrays, the
slots stepped in Rust (on ``threads`` threads, the GIL released). Each sub-env is exactly an
``OesophagusEnv``: the same scene options, the same draw of a seeded reset's scene, the same
observations, rewards and info, bit for bit (``python/tests/test_vector.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._plant import WINDOWS, VecPlant
from .env import _NOTATIONS, OBSERVATIONS, OesophagusEnv, PlantSource, _scene_source, draw_seed, reset_source
from .render import image

#: Each action's window notation, indexable by an action array (None: no step, a reset).
_WINDOWS = np.array(list(_NOTATIONS) + [None], dtype=object)


def _words(words: Any) -> np.ndarray:
    """Words of ``VecPlant.arrays``: an int64 array, or (a tube of 64 rings or more) a list of ints
    as an object array."""
    if isinstance(words, list):
        array = np.empty(len(words), dtype=object)
        array[:] = words
        return array
    return words


class OesophagusVecEnv(VectorEnv):
    """``num_envs`` copies of ``OesophagusEnv(scene, observation, render_mode, random_start)``.

    - spaces: the single env's batched (``MultiDiscrete([rings + 1] * num_envs)`` for ``"ring"``, an
      int8 ``Box`` of shape ``(num_envs, rings)`` for ``"word"``; actions ``MultiDiscrete([32] *
      num_envs)``, any integer array of shape ``(num_envs,)``).
    - autoreset: Gymnasium's default, ``NEXT_STEP``: the step after a sub-env's truncation resets it
      (its action ignored; reward 0, not truncated; the reset's observation and info).
    - seeding as ``SyncVectorEnv``: ``reset(seed=s)`` seeds sub-env i with ``s + i`` (or a list of
      seeds, one each); ``None`` keeps each sub-env's generator (seeded at random the first time).
      Each reset, autoresets too, takes one draw from the sub-env's generator, as
      ``OesophagusEnv.reset`` does. ``options``: ``scene``, ``bolus_z0`` (for every sub-env reset),
      ``reset_mask`` (a bool array: reset only those).
    - info: arrays, each with its ``_key`` mask, Gymnasium's vector info: ``firing_ring`` (int64,
      -1 when none fires: the single env's ``None``), ``dwell``, ``bolus_z``, ``distance``,
      ``steps_done``, ``sensor_word`` and ``ahead_word`` (int64 on a tube of fewer than 64 rings, else
      object arrays of ints), and after a step ``actuator_word`` and ``window`` (an object array
      of notations), masked off for a sub-env that was reset instead.
    - ``threads``: 1 (default) steps the sub-envs on the caller's thread; n > 1 on a rayon pool of n
      threads; 0 one per core.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": OesophagusEnv.metadata["render_fps"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        scene: Any = None,
        observation: str = "ring",
        render_mode: str | None = None,
        random_start: bool = False,
        threads: int = 1,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: must be an int of at least 1")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
            raise ValueError(f"threads = {threads!r}: must be 0 (one per core) or more")
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation = {observation!r}: must be one of {', '.join(OBSERVATIONS)}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._word = observation == "word"
        self._base = _scene_source(scene)
        self._source = PlantSource(random_start)
        first = self._source.plant(self._base, seed=0)
        self.rings = first.rings
        self._vec = VecPlant([first] * self.num_envs, int(threads))
        if self._word:
            self.single_observation_space = spaces.MultiBinary(self.rings)
        else:
            self.single_observation_space = spaces.Discrete(self.rings + 1)
        self.single_action_space = spaces.Discrete(WINDOWS)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        #: Each sub-env's generator (None until seeded or first used, as ``Env.np_random``).
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    @property
    def vec_plant(self) -> VecPlant:
        """The extension's ``VecPlant`` under this env."""
        return self._vec

    @property
    def threads(self) -> int:
        """Threads stepping the sub-envs."""
        return self._vec.threads

    def _reset_one(self, i: int, source: tuple, seed: int | None) -> None:
        """Sub-env i starts an episode of ``source``, as ``OesophagusEnv.reset(seed=seed)``."""
        if seed is not None:
            self._rngs[i], _ = seeding.np_random(seed)
        elif self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        plant = self._source.plant(source, seed=draw_seed(self._rngs[i]))
        if plant.rings != self.rings:
            raise ValueError(
                f"scene key `rings` = {plant.rings}: must stay {self.rings}, the spaces were made for it"
            )
        self._vec.set(i, plant)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: a list of {len(seeds)} seeds for num_envs = {n} (one per sub-env)")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"reset_mask: must be a bool array of shape ({n},) with a True, not {mask!r}"
                )
            if not self._started and not mask.all():
                raise ValueError("reset_mask: the first reset resets every sub-env")
        source = reset_source(self._base, options)
        for i in np.flatnonzero(mask):
            self._reset_one(int(i), source, seeds[i])
        self._started = True
        self._autoreset[mask] = False
        obs, info = self._unpack(self._vec.arrays(self._word), mask)
        return obs, info

    def step(self, actions: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions)
        if a.shape != (n,) or not (np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_):
            raise ValueError(
                f"actions: an array of shape {a.shape} and dtype {a.dtype}; must be {n} window indices "
                f"(integers 0 to {WINDOWS - 1}, shape ({n},))"
            )
        if a.dtype != np.int64:
            a = a.astype(np.int64)
        skip = self._autoreset
        out = self._vec.step(a, skip, self._word)
        if skip.any():  # NEXT_STEP: these sub-envs reset now instead (their actions ignored)
            for i in np.flatnonzero(skip):
                self._reset_one(int(i), self._base, None)
            out = self._vec.arrays(self._word)
        obs, info = self._unpack(out, None)
        stepped = ~skip
        info["actuator_word"], info["_actuator_word"] = _words(out[11]), stepped
        windows = _WINDOWS[np.where(stepped, a, WINDOWS)]
        info["window"], info["_window"] = windows, stepped
        truncated = out[2]
        self._autoreset = truncated.copy()
        return obs, out[1], np.zeros(n, dtype=bool), truncated, info

    def _unpack(self, out: tuple, mask: np.ndarray | None) -> tuple[np.ndarray, dict[str, Any]]:
        """The observations and base info of ``VecPlant.arrays``' tuple; info masked by ``mask``
        (None: every sub-env)."""
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        obs = out[0]
        sensor, ahead = _words(out[9]), _words(out[10])
        info = {
            "firing_ring": out[3],
            "_firing_ring": mask,
            "dwell": out[4],
            "_dwell": mask,
            "sensor_word": sensor,
            "_sensor_word": mask,
            "ahead_word": ahead,
            "_ahead_word": mask,
            "bolus_z": out[5],
            "_bolus_z": mask,
            "distance": out[6],
            "_distance": mask,
            "steps_done": out[7],
            "_steps_done": mask,
        }
        return obs, info

    def render(self):
        """With ``render_mode="rgb_array"``, each sub-env's image (``OesophagusEnv.render``), a tuple."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(image(self._vec.plant(i)) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        pass
