"""``OesophagusEnv``: the Gymnasium API over the Rust ``Plant``.

One step is one control period of the plant: the agent's window (an action index, bit d is
a(i-2+d), so the paper's human window [1 1 0 0 0] is action 3) contracts the rings around the ring
that fires now, held for the period; the reward is the bolus's axial step dz. An episode is the
scene's ``steps`` control periods and ends *truncated* (a time limit), never terminated.
"""

from __future__ import annotations

import math
import os
from collections import OrderedDict
from typing import Any, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._plant import WINDOWS, Plant, Tracker, window_notation
from .render import image

#: How many plants of distinct scenes (starts) a reset keeps: each is a converged equilibrium
#: (milliseconds to compute); a start distribution of a few dozen points stays cached.
PLANT_CACHE = 64

OBSERVATIONS = ("ring", "word")

#: Each action's window in the paper's notation, a(i-2) first.
_NOTATIONS = tuple(window_notation(a) for a in range(WINDOWS))


def _override_value(key: str, value: Any) -> str:
    """One scene override as the CLI's ``--set key=value`` text."""
    if isinstance(value, bool):
        raise ValueError(f"scene key `{key}` = {value!r}: must be a number or a word, not a bool")
    if isinstance(value, float):
        return f"{key}={value!r}" if math.isfinite(value) else f"{key}={value}"
    if isinstance(value, (int, str, np.integer, np.floating)):
        return f"{key}={value}"
    raise ValueError(f"scene key `{key}` = {value!r}: must be a number or a word")


def _scene_source(scene: Any) -> tuple[str | None, tuple[str, ...]]:
    """A scene option (None, a TOML path, or a dict of overrides) as (path, overrides)."""
    if scene is None:
        return None, ()
    if isinstance(scene, (str, os.PathLike)):
        return os.fspath(scene), ()
    if isinstance(scene, Mapping):
        return None, tuple(_override_value(str(k), v) for k, v in scene.items())
    raise ValueError(
        f"scene = {scene!r}: must be a path to a TOML scene file or a dict of scene keys to values"
    )


def draw_seed(np_random: np.random.Generator) -> int:
    """The one draw a reset takes from an env's generator: the seed of its scene's draw."""
    return int(np_random.integers(0, 2**63))


def reset_source(base: tuple, options: Mapping[str, Any] | None) -> tuple:
    """The scene source of a reset: ``base`` (the constructor's), or ``options``' scene and start."""
    options = dict(options or {})
    unknown = set(options) - {"scene", "bolus_z0"}
    if unknown:
        raise ValueError(f"reset options {sorted(unknown)}: the options are scene, bolus_z0")
    path, overrides = base
    if "scene" in options:
        path, overrides = _scene_source(options["scene"])
    if options.get("bolus_z0") is not None:
        overrides = overrides + (_override_value("bolus_z0", options["bolus_z0"]),)
    return path, overrides


class PlantSource:
    """The plants of scene sources: drawn by a seed when the source draws (a ``[family]`` table,
    or ``random_start``), else built once and cached (``PLANT_CACHE`` of them)."""

    def __init__(self, random_start: bool):
        self.random_start = bool(random_start)
        self._plants: OrderedDict[tuple, Plant] = OrderedDict()
        #: Per scene source: whether its resets draw (a family, or a random start).
        self._draws: dict[tuple, bool] = {}

    def plant(self, source: tuple[str | None, tuple[str, ...]], seed: int) -> Plant:
        """The plant of ``source``: drawn by ``seed`` when the source draws, else the one cached."""
        path, overrides = source
        draws = self._draws.get(source)
        if draws is None:
            draws = self._draws[source] = Plant.draws(path, list(overrides), self.random_start)
        if draws:
            return Plant.drawn(path, list(overrides), seed, self.random_start)
        plant = self._plants.get(source)
        if plant is None:
            plant = Plant(path, list(overrides))
            self._plants[source] = plant
            while len(self._plants) > PLANT_CACHE:
                self._plants.popitem(last=False)
        else:
            self._plants.move_to_end(source)
        return plant


class OesophagusEnv(gym.Env):
    """The particle oesophagus of the ``plant`` crate as a Gymnasium environment.

    - observation: with ``observation="ring"`` (default) the paper's state, ``Discrete(rings + 1)``:
      the firing ring, ``rings`` when no neuron fires; with ``observation="word"`` the sensor word's
      fire plane as ``MultiBinary(rings)`` (every firing ring's bit: one under the paper's
      ``sensing = "max"``, several under ``"peaks"`` or ``"threshold"``).
    - action: ``Discrete(32)``, the 5-bit window a(i-2)..a(i+2) around the firing ring, bit d =
      a(i-2+d) (``window_notation(3) == "11000"``, the human window). No ring firing: nothing contracts.
    - reward: the bolus's axial displacement over the step, dz (positive is forward).
    - episode: the scene's ``steps`` control periods; ``truncated`` at the end, never ``terminated``.
    - info: ``firing_ring`` (``None`` when none fires), ``dwell`` (consecutive steps the ring has fired,
      1 on the first, at most 65535; 0 when none fires), ``sensor_word`` (the fire plane as an int, bit k
      = ring k), ``ahead_word`` (the firing rings with the bolus ahead of their centre, a side sensor's),
      ``actuator_word`` (the rings held, after a step), ``window`` (its notation), ``bolus_z``, ``distance`` (the displacement since the start, the
      CLI's ``final_dz`` at the end), ``steps_done``.

    ``scene`` (constructor, or ``reset(options={"scene": ...})``) is a TOML scene file or a dict of
    scene keys to values (the CLI's ``--set``); ``options={"bolus_z0": z}`` moves the start. Options
    apply to that episode only; a reset without them goes back to the constructor's scene. The ring
    count fixes the spaces, so a reset cannot change ``rings``.

    Seeding: a scene file with a ``[family]`` table (its ranges and fault draws), or
    ``random_start=True`` (the bolus anywhere on the tube, as ``train`` draws starts), makes each
    reset draw the episode's scene from the env's ``np_random``: ``reset(seed=s)`` fixes the draw,
    and the resets after it follow from ``s`` (Gymnasium's rule). A fixed scene starts the same way
    at every reset, whatever the seed.

    The firing ring, its dwell and the ``"ring"`` observation are the controller's reading of the
    sensor word (the extension's ``Tracker`` of the paper's state space), never decoded in Python,
    exactly as the Rust controller reads it: a word of several firing rings is "none" to it (a
    central state space reads one firing neuron).
    """

    #: ``render_fps``: one frame per control step at the default dt = 0.025, in real time.
    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(
        self,
        scene: Any = None,
        observation: str = "ring",
        render_mode: str | None = None,
        random_start: bool = False,
    ):
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation = {observation!r}: must be one of {', '.join(OBSERVATIONS)}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        self.render_mode = render_mode
        self._observation = observation
        self._base = _scene_source(scene)
        self._random_start = bool(random_start)
        self._source = PlantSource(random_start)
        self._plant = self._source.plant(self._base, seed=0)
        self.rings = self._plant.rings
        if observation == "ring":
            self.observation_space = spaces.Discrete(self.rings + 1)
        else:
            self.observation_space = spaces.MultiBinary(self.rings)
        self.action_space = spaces.Discrete(WINDOWS)
        #: The paper's state space: row = firing ring, ``rings`` for "none" (the "ring" observation).
        self._tracker = Tracker(self.rings)
        self._z0, self._steps, self._steps_done = self._plant.bolus_z, self._plant.steps, 0

    @property
    def plant(self) -> Plant:
        """The Rust plant of the current episode."""
        return self._plant

    def _observe(self, word: int) -> Any:
        row = self._tracker.observe(word, self._plant.ahead())
        if self._observation == "ring":
            return row
        return np.array([(word >> k) & 1 for k in range(self.rings)], dtype=np.int8)

    def _info(self, word: int) -> dict[str, Any]:
        bolus_z = self._plant.bolus_z
        return {
            "firing_ring": self._tracker.ring,
            "dwell": self._tracker.dwell,
            "sensor_word": word,
            "ahead_word": self._plant.ahead(),
            "bolus_z": bolus_z,
            # As the CLI's final_dz: the position now less the start's (not a sum of steps).
            "distance": bolus_z - self._z0,
            "steps_done": self._steps_done,
        }

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        source = reset_source(self._base, options)
        # One draw from the env's generator every reset (seeded by `seed`, else continuing).
        plant = self._source.plant(source, seed=draw_seed(self.np_random))
        if plant.rings != self.rings:
            raise ValueError(
                f"scene key `rings` = {plant.rings}: must stay {self.rings}, the spaces were made for it"
            )
        self._plant = plant
        word = plant.reset()
        self._z0, self._steps, self._steps_done = plant.bolus_z, plant.steps, 0
        self._tracker.reset()
        return self._observe(word), self._info(word)

    def render(self):
        """With ``render_mode="rgb_array"``, the tube now as an (H, W, 3) uint8 image (a side view:
        membrane particles, the contracting rings red, the bolus amber; ``peristalsis_gym.render``);
        else None."""
        if self.render_mode == "rgb_array":
            return image(self._plant)
        return None

    def step(self, action: Any):
        if self._steps_done >= self._steps:
            raise RuntimeError("the episode is over (truncated): call reset() first")
        if not (isinstance(action, (int, np.integer)) and 0 <= action < WINDOWS):
            if not self.action_space.contains(action):  # e.g. a 0-d integer array
                raise ValueError(f"action = {action!r}: must be a window index 0 to {WINDOWS - 1}")
        action = int(action)
        word, dz, actuator = self._plant.step(action)
        self._steps_done += 1
        observation = self._observe(word)
        info = self._info(word)
        info["actuator_word"] = actuator
        info["window"] = _NOTATIONS[action]
        truncated = self._steps_done >= self._steps
        return observation, dz, False, truncated, info
