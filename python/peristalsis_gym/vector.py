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
      ``steps_done``, ``sensor_word`` and ``ahead_word`` (int64: the paper's state space, so the env, has at most
      32 rings), and after a step ``actuator_word`` and ``window`` (an object array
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
        #: Whether any sub-env autoresets at the next step.
        self._pending = False
        self._shape = (self.num_envs,)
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
        self._pending = bool(self._autoreset.any())
        out = self._vec.arrays(self._word)
        return self._unpack(out, mask)

    def step(self, actions: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = actions
        if type(a) is not np.ndarray or a.dtype != np.int64 or a.shape != self._shape:  # the fast path
            a = np.asarray(actions)
            if a.shape != self._shape or not (np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_):
                raise ValueError(
                    f"actions: an array of shape {a.shape} and dtype {a.dtype}; must be {self.num_envs} "
                    f"window indices (integers 0 to {WINDOWS - 1}, shape ({self.num_envs},))"
                )
            a = a.astype(np.int64)
        if self._pending:
            # NEXT_STEP: the sub-envs truncated last step reset now instead (their actions ignored).
            skip = self._autoreset
            self._vec.step(a, skip, self._word)
            for i in np.flatnonzero(skip):
                self._reset_one(int(i), self._base, None)
            out = self._vec.arrays(self._word)
            windows = _WINDOWS[np.where(skip, WINDOWS, a)]
        else:
            out = self._vec.step(a, None, self._word)
            windows = _WINDOWS[a]
        # Row views of the packed arrays (one allocation each on the Rust side); the fast path.
        word, floats, ints, flags, self._pending = out
        truncated, stepped, every = flags[0], flags[1], flags[2]
        info = {
            "firing_ring": ints[1],
            "_firing_ring": every,
            "dwell": ints[2],
            "_dwell": every,
            "sensor_word": ints[4],
            "_sensor_word": every,
            "ahead_word": ints[5],
            "_ahead_word": every,
            "bolus_z": floats[1],
            "_bolus_z": every,
            "distance": floats[2],
            "_distance": every,
            "steps_done": ints[3],
            "_steps_done": every,
            "actuator_word": ints[6],
            "_actuator_word": stepped,
            "window": windows,
            "_window": stepped,
        }
        if self._pending:
            self._autoreset = truncated.copy()
        return ints[0] if word is None else word, floats[0], flags[3], truncated, info

    def _unpack(self, out: tuple, mask: np.ndarray | None) -> tuple[np.ndarray, dict[str, Any]]:
        """The observations and base info of ``VecPlant.arrays``' tuple (row views of its arrays);
        info masked by ``mask`` (None: every sub-env)."""
        floats, ints, flags = out[1], out[2], out[3]
        if mask is None:
            mask = flags[2]
        obs = ints[0] if out[0] is None else out[0]
        info = {
            "firing_ring": ints[1],
            "_firing_ring": mask,
            "dwell": ints[2],
            "_dwell": mask,
            "sensor_word": ints[4],
            "_sensor_word": mask,
            "ahead_word": ints[5],
            "_ahead_word": mask,
            "bolus_z": floats[1],
            "_bolus_z": mask,
            "distance": floats[2],
            "_distance": mask,
            "steps_done": ints[3],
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
