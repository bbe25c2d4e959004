"""Pillow rendering of the Block2D world (no display needed): walls and ledges, block, ego, tether, goal outline."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from PIL import Image, ImageDraw

from eval_envs.block2d.env import BLOCK_CORNER_RADIUS, GRID_SIZE, LEDGES, WALL_RADIUS

if TYPE_CHECKING:
    from eval_envs.block2d.env import Block2DEnv

BACKGROUND = (245, 245, 240)
WALL_COLOR = (60, 60, 60)
BLOCK_COLOR = (70, 130, 200)
EGO_COLOR = (220, 50, 40)
TETHER_COLOR = (30, 160, 60)
GOAL_COLOR = (240, 160, 0)


def _box_corners(x: float, y: float, angle: float, half_w: float, half_h: float) -> list[tuple[float, float]]:
    """Image-space corners of a rotated box centred at world (x, y) (image y points down)."""
    c, s = math.cos(angle), math.sin(angle)
    corners = []
    for dx, dy in ((-half_w, -half_h), (half_w, -half_h), (half_w, half_h), (-half_w, half_h)):
        wx = x + c * dx - s * dy
        wy = y + s * dx + c * dy
        corners.append((wx, GRID_SIZE - wy))
    return corners


class Block2DRenderer:
    """Draws 400 x 400 RGB frames; the static background is drawn once."""

    def __init__(self) -> None:
        size = int(GRID_SIZE)
        self._background = Image.new("RGB", (size, size), BACKGROUND)
        draw = ImageDraw.Draw(self._background)
        width = int(2 * WALL_RADIUS)
        corners = [(0.0, 0.0), (0.0, GRID_SIZE), (GRID_SIZE, GRID_SIZE), (GRID_SIZE, 0.0), (0.0, 0.0)]
        draw.line([(x, GRID_SIZE - y) for x, y in corners], fill=WALL_COLOR, width=width)
        for (ax, ay), (bx, by) in LEDGES:
            draw.line([(ax, GRID_SIZE - ay), (bx, GRID_SIZE - by)], fill=WALL_COLOR, width=width)

    def draw(self, env: Block2DEnv, goal_environment_state: np.ndarray | None = None) -> np.ndarray:
        world = env.world
        image = self._background.copy()
        draw = ImageDraw.Draw(image)
        half_w, half_h = (0.5 * s + BLOCK_CORNER_RADIUS for s in world.layout.block_size)
        bx, by = world.block.position
        draw.polygon(_box_corners(bx, by, world.block.angle, half_w, half_h), fill=BLOCK_COLOR)
        ex, ey = world.ego.position
        half_ego = 0.5 * env.ego_size
        draw.polygon(_box_corners(ex, ey, 0.0, half_ego, half_ego), fill=EGO_COLOR)
        if world.tether is not None:
            draw.line([(ex, GRID_SIZE - ey), (bx, GRID_SIZE - by)], fill=TETHER_COLOR, width=3)
        if goal_environment_state is not None:
            goal = np.asarray(goal_environment_state, dtype=np.float64)
            gx, gy, angle = float(goal[0]), float(goal[1]), float(goal[4])
            goal_half_w = 0.5 * float(goal[6]) + BLOCK_CORNER_RADIUS
            goal_half_h = 0.5 * float(goal[7]) + BLOCK_CORNER_RADIUS
            corners = _box_corners(gx, gy, angle, goal_half_w, goal_half_h)
            draw.line(corners + corners[:1], fill=GOAL_COLOR, width=2)
        return np.asarray(image, dtype=np.uint8).copy()
