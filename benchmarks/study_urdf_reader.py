"""The package's URDF reader beside yourdfpy: what each does with bad files, and parse times per hand.

Prints the figures of docs/decisions.md ("URDF reading"); run with the hand-asset directory set:

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_urdf_reader.py
"""

from __future__ import annotations

import logging
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import yourdfpy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "hands"))

from conftest import TOY_URDF  # noqa: E402 - the toy hand of the tests, with a mimic of a mimic

from lerobot_anydexrt.errors import HandSpecError  # noqa: E402
from lerobot_anydexrt.hands import builtin_hands, load_hand  # noqa: E402
from lerobot_anydexrt.hands.urdf import read_urdf  # noqa: E402

LIMIT = '<limit lower="0" upper="1.2"/>'
CASES = {
    "a mimic of a mimic": TOY_URDF,
    "not XML": "<robot><link",
    "root element not <robot>": '<?xml version="1.0"?><foo/>',
    "revolute joint without <limit>": TOY_URDF.replace(LIMIT, ""),
    "limit not a number": TOY_URDF.replace('lower="0" upper="1.2"', 'lower="zero" upper="1.2"'),
    "<mimic> of an unknown joint": TOY_URDF.replace('<mimic joint="index_pip"', '<mimic joint="nope"'),
    "joint naming an undefined link": TOY_URDF.replace('<child link="thumb_1"/>', '<child link="ghost"/>'),
    "all-zero <axis>": TOY_URDF.replace(f'<axis xyz="0 1 0"/>{LIMIT}', f'<axis xyz="0 0 0"/>{LIMIT}'),
    "lower limit above upper": TOY_URDF.replace('lower="0" upper="1.2"', 'lower="2" upper="1.2"'),
    "unknown joint type": TOY_URDF.replace('name="thumb_cmc" type="revolute"', 'name="thumb_cmc" type="spherical"'),
}


def _median_ms(fn, n: int = 20) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000 * float(np.median(times))


def _yourdfpy(path: Path, scene_graph: bool = False) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(path), build_scene_graph=scene_graph, load_meshes=False, load_collision_meshes=False)


class _Messages(logging.Handler):
    """Collects what yourdfpy logs (it reports a mimic it cannot follow as a log line, not an error)."""

    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(record.getMessage())


def main() -> None:
    messages = _Messages()
    logging.getLogger("yourdfpy").addHandler(messages)
    logging.getLogger("yourdfpy").propagate = False
    for name in builtin_hands():
        urdf = Path(load_hand(name).spec.urdf)
        ours, theirs = _median_ms(lambda u=urdf: read_urdf(u)), _median_ms(lambda u=urdf: _yourdfpy(u))
        print(f"{name}: package reader {ours:.2f} ms, yourdfpy (no scene graph) {theirs:.2f} ms (median of 20)")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (case, text) in enumerate(CASES.items()):
            path = Path(tmp) / f"case{i}.urdf"
            path.write_text(text)
            try:
                read_urdf(path)
                ours = "accepted"
            except HandSpecError as exc:
                ours = f"HandSpecError: {exc}"
            messages.lines.clear()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    robot = _yourdfpy(path, scene_graph=True)
                    theirs = f"loaded ({len(robot.actuated_joint_names)} actuated joints)"
                except Exception as exc:  # noqa: BLE001 - recording whatever yourdfpy raises is the point
                    theirs = f"{type(exc).__name__}: {str(exc)[:80]}"
            logged = "; ".join(sorted(set(messages.lines)))[:200]
            print(f"- {case}\n    package: {ours}\n    yourdfpy: {theirs}; {len(caught)} warning(s); logged: {logged}")


if __name__ == "__main__":
    main()
