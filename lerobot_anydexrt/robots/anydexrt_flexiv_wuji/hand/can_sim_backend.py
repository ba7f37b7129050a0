"""`--robot.hand=can_sim`: the CAN hand backend talking to a simulated CAN hand started in the same process.

python-can's `virtual` interface links the buses of one process only, so `--robot.hand=can
--robot.can_interface=virtual` from the command line finds no device. This backend starts the simulated
device (`can_sim.SimulatedCanHand`, one node per joint) on a virtual channel of its own in `connect()` and
drives it with the real driver (`can_driver.CanHand`), so every frame of the protocol is exchanged as with
a real hand; `close()` disables the joints and stops the device.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from functools import partial

import can
import numpy as np

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_driver import CanHand
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_sim import SimulatedCanHand

_CHANNELS = itertools.count()


class SimulatedCanHandBackend:
    """A `HandBackend`: `CanHand` on a private virtual channel, with the simulated device behind it."""

    def __init__(
        self,
        joint_names: Sequence[str],
        node_ids: Sequence[int],
        lower: np.ndarray,
        upper: np.ndarray,
        start: np.ndarray,
        timeout_s: float,
        time_constant_s: float,
    ) -> None:
        self.channel = f"anydexrt-can-sim-{next(_CHANNELS)}"
        self._device_args = (self.channel, list(node_ids), lower, upper, start, time_constant_s)
        self._driver = CanHand(
            partial(can.Bus, interface="virtual", channel=self.channel), joint_names, node_ids, timeout_s
        )
        self.device: SimulatedCanHand | None = None

    def connect(self) -> None:
        self.device = SimulatedCanHand(*self._device_args)
        self.device.start()
        self._driver.connect()

    def read(self) -> np.ndarray:
        return self._driver.read()

    def send(self, q: np.ndarray) -> None:
        self._driver.send(q)

    def close(self, disable_joints: bool = True) -> None:
        try:
            self._driver.close(disable_joints=disable_joints)
        finally:
            if self.device is not None:
                self.device.close()
                self.device = None
