"""Fake `flexivrdk` and `wujihandpy` modules that record the calls a backend makes.

They mirror the real SDKs' names and signatures (flexivrdk 1.9.4, wujihandpy 1.8), so a test that
passes against them checks the call sequence a real robot would see.
"""

from __future__ import annotations

import types
from types import SimpleNamespace

import numpy as np


def fake_flexivrdk(calls: list, *, fault=False, clears=True, operational_after=1, fail_on=None):
    """A `flexivrdk` module; `calls` receives (name, args) tuples; `fail_on` names a method that raises."""

    class Robot:
        def __init__(self, robot_sn):
            calls.append(("Robot", robot_sn))
            self._fault = fault
            self._polls = 0

        def _record(self, name, *args, **kwargs):
            calls.append((name, *args, *(sorted(kwargs.items()) if kwargs else ())))
            if name == fail_on:
                raise RuntimeError(f"{name} failed")

        def fault(self):
            self._record("fault")
            return self._fault

        def ClearFault(self, timeout_sec=30):  # noqa: N802
            self._record("ClearFault", timeout_sec)
            self._fault = not clears
            return clears

        def Enable(self):  # noqa: N802
            self._record("Enable")

        def operational(self):
            self._polls += 1
            return self._polls >= operational_after

        def SwitchMode(self, mode):  # noqa: N802
            self._record("SwitchMode", mode)

        def ExecutePrimitive(self, primitive_name, input_params, block_until_started=True):  # noqa: N802
            self._record("ExecutePrimitive", primitive_name, input_params)

        def primitive_states(self):
            return {"terminated": 1}

        def states(self):
            return SimpleNamespace(q=[0.1] * 7, tcp_pose=[0.5, 0.0, 0.4, 0.0, 0.0, 1.0, 0.0])

        def SendCartesianMotionForce(self, pose, wrench=(0.0,) * 6, velocity=(0.0,) * 6, **limits):  # noqa: N802
            self._record("SendCartesianMotionForce", list(pose), list(wrench), **limits)

        def Stop(self):  # noqa: N802
            self._record("Stop")

    module = types.ModuleType("flexivrdk")
    module.Robot = Robot
    module.Mode = SimpleNamespace(
        NRT_PRIMITIVE_EXECUTION="NRT_PRIMITIVE_EXECUTION", NRT_CARTESIAN_MOTION_FORCE="NRT_CARTESIAN_MOTION_FORCE"
    )
    return module


def fake_wujihandpy(calls: list, *, error_codes=None, fail_on=None):
    """A `wujihandpy` module whose hand starts at positions 0.01 * (flat index)."""
    present = np.arange(20, dtype=float).reshape(5, 4) * 0.01

    def record(name, *args):
        calls.append((name, *args))
        if name == fail_on:
            raise RuntimeError(f"{name} failed")

    class LowPass:
        def __init__(self, cutoff_freq=10.0):
            self.cutoff_freq = cutoff_freq

    class Controller:
        def __enter__(self):
            record("controller.__enter__")
            return self

        def __exit__(self, *exc):
            record("controller.__exit__")

        def set_joint_target_position(self, value_array):
            record("set_joint_target_position", np.array(value_array))

        def get_joint_actual_position(self):
            return present.copy()

    class Hand:
        def __init__(self, serial_number=None, side=None):
            record("Hand", serial_number)

        def read_joint_error_code(self, timeout=0.5):
            return np.zeros((5, 4), dtype=np.uint32) if error_codes is None else error_codes

        def read_joint_actual_position(self, timeout=0.5):
            return present.copy()

        def realtime_controller(self, enable_upstream, filter):
            record("realtime_controller", enable_upstream, filter.cutoff_freq)
            return Controller()

        def write_joint_enabled(self, value, timeout=0.5):
            record("write_joint_enabled", value)

    module = types.ModuleType("wujihandpy")
    module.Hand = Hand
    module.filter = SimpleNamespace(LowPass=LowPass)
    return module
