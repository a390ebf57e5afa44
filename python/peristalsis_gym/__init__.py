"""The peristalsis plant as a Gymnasium environment.

``OesophagusEnv`` is a ``gymnasium.Env``: observation = the sensor word (which ring fires),
action = a 5-bit window around the firing ring, reward = the bolus's axial step dz. ``Plant`` is
the thin Rust door under it (the ``plant`` crate's oesophagus), for agents that want the bus itself;
``Tracker`` is the controller's reading of sensor words into firing ring, dwell and table row.
``OesophagusVecEnv`` is a ``gymnasium.vector.VectorEnv`` of N of them stepped in one call (``VecPlant``).
"""

from ._plant import (
    HUMAN_WINDOW,
    SCENE_KEYS,
    WINDOW_LEN,
    WINDOWS,
    BlowUpError,
    Plant,
    Tracker,
    VecPlant,
    window_index,
    window_notation,
)
from .env import OesophagusEnv
from .vector import OesophagusVecEnv

__all__ = [
    "HUMAN_WINDOW",
    "SCENE_KEYS",
    "WINDOW_LEN",
    "WINDOWS",
    "BlowUpError",
    "OesophagusEnv",
    "OesophagusVecEnv",
    "Plant",
    "Tracker",
    "VecPlant",
    "window_index",
    "window_notation",
]

try:
    from gymnasium.envs.registration import register

    register(
        id="peristalsis_gym/Oesophagus-v0",
        entry_point="peristalsis_gym.env:OesophagusEnv",
        # gymnasium.make_vec(..., vectorization_mode="vector_entry_point"): the plants stepped in Rust.
        vector_entry_point="peristalsis_gym.vector:OesophagusVecEnv",
    )
except Exception:  # registered already (a reload), or an old gymnasium: the class still works
    pass
