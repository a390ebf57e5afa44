"""The tube as a picture: a side view of one plant (``render_mode="rgb_array"``).

z runs left to right (the tube is periodic in z: z mod L), x bottom to top; every membrane particle
is a dark dot, the particles of the rings contracting over the last step red on a pale red band
(the ring's span in z), and each bolus bead an amber disk of its diameter. Pure numpy.
"""

from __future__ import annotations

import numpy as np

from ._plant import Plant

#: Colours (RGB).
BACKGROUND = (245, 245, 245)
BAND = (255, 205, 205)
PARTICLE = (70, 70, 70)
CONTRACTING = (220, 30, 30)
BOLUS = (230, 160, 20)

#: Pixels per unit length, at most (a long tube is scaled to at most ``MAX_WIDTH`` pixels).
SCALE = 64.0
MAX_WIDTH = 1024
#: The view's half height, in tube radii (room for the wall and a bulge).
HALF_HEIGHT = 1.6


def frame(plant: Plant) -> tuple[float, int, int, float]:
    """The view of ``plant``: (pixels per unit, height, width, x at the top row)."""
    length, radius = plant.geometry
    scale = min(SCALE, MAX_WIDTH / length)
    top = HALF_HEIGHT * radius
    return scale, int(round(2 * top * scale)), int(round(length * scale)), top


def pixel(plant: Plant, x, z):
    """Row and column of points at ``x`` and ``z`` (arrays; z wrapped into the tube), floats."""
    scale, _, _, top = frame(plant)
    length, _ = plant.geometry
    return (top - np.asarray(x, dtype=float)) * scale, np.mod(np.asarray(z, dtype=float), length) * scale


def image(plant: Plant) -> np.ndarray:
    """The side view of ``plant`` now, an (H, W, 3) uint8 array."""
    scale, height, width, _ = frame(plant)
    length, _ = plant.geometry
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    rings = plant.rings
    spacing = length / rings
    contracting = plant.contracting
    for k in contracting:
        lo, hi = int(round(k * spacing * scale)), int(round((k + 1) * spacing * scale))
        img[:, max(lo, 0) : min(hi, width)] = BAND
    rows, cols = np.mgrid[0:height, 0:width]
    for _, diameter, x, _, z in plant.beads:
        r0, c0 = pixel(plant, x, z)
        radius = diameter / 2 * scale
        for shift in (-width, 0, width):  # periodic in z: a bead across the seam shows on both sides
            inside = (rows - r0) ** 2 + (cols - (c0 + shift)) ** 2 <= radius**2
            img[inside] = BOLUS
    membrane = plant.membrane
    r, c = pixel(plant, membrane[:, 0], membrane[:, 2])
    r, c = np.round(r).astype(int), np.round(c).astype(int)
    per_ring = len(membrane) // rings
    hot = np.zeros(len(membrane), dtype=bool)
    for k in contracting:
        hot[k * per_ring : (k + 1) * per_ring] = True
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            rr, cc = r + dr, np.mod(c + dc, width)
            ok = (rr >= 0) & (rr < height)
            img[rr[ok & ~hot], cc[ok & ~hot]] = PARTICLE
            img[rr[ok & hot], cc[ok & hot]] = CONTRACTING
    return img
