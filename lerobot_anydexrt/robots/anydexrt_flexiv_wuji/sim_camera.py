"""`--robot.sim_camera=true`: a LeRobot camera that renders the robot's measured state as a small image.

Why: most LeRobot policies (ACT, diffusion, ...) refuse state-only inputs, and the mock backends have
no real camera, so a dataset recorded on embedded defaults could not be trained on. This camera sits
in `robot.cameras` like any LeRobot camera (so `lerobot-record` sizes its image writers for it and
stores it as `observation.images.sim`) and draws one bar per hand joint (green, height = position
within the joint's limits) and per TCP axis (red, position within the workspace box). It is a
pipeline stand-in, not vision: a policy trained on it sees nothing the state does not already hold.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from lerobot.cameras.camera import Camera
from numpy.typing import NDArray

SIM_CAMERA_KEY = "sim"
_BACKGROUND = 32


def render_bars(hand_unit: np.ndarray, tcp_unit: np.ndarray, height: int, width: int) -> NDArray[np.uint8]:
    """An (height, width, 3) uint8 image: one bar per value in [0, 1], hand joints then TCP axes.

    Bars fill from the bottom; their blue channel encodes the bar index so neighbours stay apart.
    """
    values = np.clip(np.concatenate([hand_unit, tcp_unit]), 0.0, 1.0)
    image = np.full((height, width, 3), _BACKGROUND, dtype=np.uint8)
    edges = np.linspace(0, width, len(values) + 1).round().astype(int)
    rows = np.arange(height)[::-1, None]  # row 0 is the top of the image
    for i, (v, lo, hi) in enumerate(zip(values, edges[:-1], edges[1:], strict=True)):
        filled = rows < round(v * height)
        colour = (0, 255, 0) if i < len(hand_unit) else (255, 0, 0)
        bar = np.where(filled[..., None], np.array([*colour[:2], 80 + 175 * i // max(len(values) - 1, 1)]), _BACKGROUND)
        image[:, lo:hi] = bar.astype(np.uint8)
    return image


class SimCamera(Camera):
    """A camera whose frame is `render()`; owned by the robot, so it never opens a device."""

    def __init__(
        self, render: Callable[[], NDArray[np.uint8]], height: int, width: int, fps: int | None = None
    ) -> None:
        # Camera.__init__ only copies fps / width / height from a config; there is no config to parse here.
        self.fps, self.width, self.height = fps, width, height
        self.use_rgb = True
        self._render = render
        self._connected = False

    @property
    def is_connected(self) -> bool:
        return self._connected

    @staticmethod
    def find_cameras() -> list[dict[str, Any]]:
        """Nothing to discover: the camera exists only inside the robot."""
        return []

    def connect(self, warmup: bool = True) -> None:
        self._connected = True

    def read(self) -> NDArray[Any]:
        return self._render()

    def async_read(self, timeout_ms: float = 200) -> NDArray[Any]:
        return self._render()

    def read_latest(self, max_age_ms: int = 500) -> NDArray[Any]:
        return self._render()

    def disconnect(self) -> None:
        self._connected = False
