"""The optimisation baseline (AnyTeleop): `dex-retargeting`'s vector optimizer and DexPilot, as a library
behind the metrics' retargeter protocol `retarget(x (N, 5, 3), q_init (N, D) | None) -> q (N, D)`.

Configs are generated from the hand model, not copied from dex-retargeting's files: the URDF is the
spec's, re-rooted at the spec's root link with a fixed link added at each fingertip (so the tip offset of
the spec counts and every hand, including a user's, gets a config); vectors run from the last link that
all fingertip chains share (the palm: Shadow's shipped config uses "palm" too, which keeps its wrist
joints out of the vectors) to each fingertip; only the hand model's finger joints are optimised, other
joints stay at the model's neutral values; joints are mapped by name, because dex-retargeting orders them
depth-first (Pinocchio) and the hand model in URDF order.

`scaling_factor` is the one from dex-retargeting's shipped configs where it has one (Allegro and LEAP
1.6, Shadow 1.2, Inspire 1.15, Ability 1.0). Other hands (Wuji, XHand, a user's) get the ratio of the
robot's palm-to-middle-fingertip length at the neutral pose to the human's (wrist to middle fingertip,
`HUMAN_HAND_LENGTH_M`), which is how those factors are described ("Allegro is 1.6 times larger").

The offline protocol of the benchmark: `low_pass_alpha = 1` (no filter), `normal_delta = 0` (no
temporal term), every sample solved from one fixed initial guess (the middle of the joint limits) unless
`q_init` gives a warm start, and DexPilot's projection state reset before every sample. Teleoperation
settings (`offline=False`) keep dex-retargeting's defaults and its state between frames.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS, MEDIAPIPE_TIPS
from lerobot_anydexrt.hands.urdf import read_urdf
from lerobot_anydexrt.metrics._checks import checked

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel

# dex-retargeting's shipped scaling factors (configs/teleop/*_right.yml of dex-retargeting 0.5.0).
SHIPPED_SCALING: dict[str, float] = {"allegro": 1.6, "leap": 1.6, "shadow": 1.2, "inspire": 1.15, "ability": 1.0}
# Adult hand length, wrist crease to middle fingertip (adult range 174-194 mm).
HUMAN_HAND_LENGTH_M = 0.185
KINDS = ("vector", "dexpilot")
_TIP_LINK = "anydexrt_{finger}_tip"


def _import_dex_retargeting() -> Any:
    try:
        import dex_retargeting.retargeting_config as config
    except ImportError as exc:
        raise AnyDexRTError(
            f"The optimisation baseline needs dex-retargeting ({exc}); install it with `pip install -e '.[bench]'`."
        ) from None
    return config


def _descendants(root: ET.Element, link: str) -> set[str]:
    children: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint.find("child").get("link"))
    out, todo = {link}, [link]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def peer_urdf(hand: HandModel) -> str:
    """The hand's URDF re-rooted at its spec root link, with a fixed link at each fingertip (tip offset)."""
    spec = hand.spec
    root = ET.fromstring(Path(spec.urdf).read_text(encoding="utf-8"))
    keep = _descendants(root, spec.root_link)
    for element in list(root):
        outside_link = element.tag == "link" and element.get("name") not in keep
        outside_joint = element.tag == "joint" and element.find("parent").get("link") not in keep
        if outside_link or outside_joint:
            root.remove(element)
        elif element.tag not in ("link", "joint"):
            root.remove(element)  # materials, transmissions, gazebo tags: not kinematics
    for finger, finger_spec in spec.fingers.items():
        name = _TIP_LINK.format(finger=finger)
        ET.SubElement(root, "link", {"name": name})
        joint = ET.SubElement(root, "joint", {"name": f"{name}_joint", "type": "fixed"})
        ET.SubElement(joint, "parent", {"link": finger_spec.tip_link})
        ET.SubElement(joint, "child", {"link": name})
        ET.SubElement(
            joint, "origin", {"xyz": " ".join(repr(float(v)) for v in finger_spec.tip_offset), "rpy": "0 0 0"}
        )
    return ET.tostring(root, encoding="unicode")


def palm_link(hand: HandModel) -> str:
    """The last link shared by every fingertip chain (the vectors' origin)."""
    tree = read_urdf(Path(hand.spec.urdf))
    chains = [
        [hand.spec.root_link] + [j.child for j in tree.path_joints(hand.spec.root_link, fs.tip_link)]
        for fs in hand.spec.fingers.values()
    ]
    common = hand.spec.root_link
    for links in zip(*chains):
        if len(set(links)) > 1:
            break
        common = links[0]
    return common


def scaling_factor(hand: HandModel) -> float:
    """dex-retargeting's shipped factor for the hand, else robot / human hand length (see module doc)."""
    if hand.name in SHIPPED_SCALING:
        return SHIPPED_SCALING[hand.name]
    import pinocchio as pin

    model = pin.buildModelFromXML(peer_urdf(hand))
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    middle = FINGERS.index("middle")
    tip = data.oMf[model.getFrameId(_TIP_LINK.format(finger=hand.fingers[middle]))].translation
    palm = data.oMf[model.getFrameId(palm_link(hand))].translation
    return round(float(np.linalg.norm(tip - palm)) / HUMAN_HAND_LENGTH_M, 3)


def optimizer_config(
    hand: HandModel, kind: str = "vector", offline: bool = True, urdf_path: str | None = None
) -> dict[str, Any]:
    """A dex-retargeting `RetargetingConfig` dict for the hand (as data; `urdf_path` where `peer_urdf` is written)."""
    if kind not in KINDS:
        raise AnyDexRTError(f"Unknown optimizer {kind!r}; use one of {', '.join(KINDS)}.")
    n = len(hand.fingers)
    tips = [_TIP_LINK.format(finger=f) for f in hand.fingers]
    origin = palm_link(hand)
    finger_joints = sorted({int(j) for js in hand.finger_joints.values() for j in js})
    config: dict[str, Any] = {
        "urdf_path": urdf_path or str(hand.spec.urdf),
        "target_joint_names": [hand.joint_names[j] for j in finger_joints],
        "scaling_factor": scaling_factor(hand),
        "low_pass_alpha": 1.0 if offline else 0.2,
    }
    if kind == "vector":
        config |= {
            "type": "vector",
            "target_origin_link_names": [origin] * n,
            "target_task_link_names": tips,
            "target_link_human_indices": [[0] * n, list(MEDIAPIPE_TIPS[:n])],
        }
        if offline:
            config["normal_delta"] = 0.0
    else:
        config |= {"type": "DexPilot", "wrist_link_name": origin, "finger_tip_link_names": tips}
    return config


class OptimizationRetargeter:
    """dex-retargeting behind the retargeter protocol; `retarget(x, q_init)` for metrics, `step(tips)` for streams."""

    def __init__(self, hand: HandModel, kind: str = "vector", offline: bool = True):
        config_module = _import_dex_retargeting()
        self.hand, self.kind, self.offline = hand, kind, offline
        self._dir = tempfile.TemporaryDirectory(prefix="anydexrt-dexrt-")
        urdf = Path(self._dir.name) / f"{hand.name}.urdf"
        urdf.write_text(peer_urdf(hand), encoding="utf-8")
        self.config = optimizer_config(hand, kind, offline, str(urdf))
        self.seq = config_module.RetargetingConfig.from_dict(dict(self.config)).build()
        optimizer = self.seq.optimizer
        if offline:
            optimizer.norm_delta = 0.0  # DexPilot's build() does not pass normal_delta on
        self._indices = np.asarray(optimizer.target_link_human_indices)
        names = self.seq.joint_names
        self._to_hand = np.array([names.index(n) for n in hand.joint_names])  # pinocchio order -> hand order
        neutral = dict(zip(hand.joint_names, hand.neutral_q()))
        self._fixed_q = np.array([neutral.get(n, 0.0) for n in optimizer.fixed_joint_names], dtype=np.float32)
        rotation = Rotation.from_euler("xyz", hand.spec.base_rotation).as_matrix()
        self._to_root = rotation.T  # shared convention -> URDF root axes

    def _reference(self, tips: np.ndarray) -> np.ndarray:
        """dex-retargeting's reference vectors from human fingertips (5, 3): MediaPipe points, wrist at 0."""
        keypoints = np.zeros((21, 3))
        keypoints[list(MEDIAPIPE_TIPS)] = tips @ self._to_root.T
        return keypoints[self._indices[1]] - keypoints[self._indices[0]]

    def _reset(self, q_init: np.ndarray | None) -> None:
        self.seq.reset()
        if hasattr(self.seq.optimizer, "projected"):
            self.seq.optimizer.projected[:] = False
        if q_init is not None:
            robot = np.zeros(len(self.seq.joint_names))
            robot[self._to_hand] = q_init
            self.seq.set_qpos(robot)

    def step(self, tips: np.ndarray) -> np.ndarray:
        """One frame (5, 3) -> joints (D,) in the hand's order, continuing from the previous frame."""
        robot = self.seq.retarget(self._reference(np.asarray(tips, dtype=np.float64)), fixed_qpos=self._fixed_q)
        return np.asarray(robot, dtype=np.float64)[self._to_hand]

    def retarget(self, x: np.ndarray, q_init: np.ndarray | None = None) -> np.ndarray:
        """Offline protocol: each row (N, 5, 3) solved from the fixed initial guess or from its q_init row."""
        x = checked("human fingertips", x, ("N", len(FINGERS), 3))
        if q_init is not None:
            q_init = checked("q_init", q_init, (len(x), self.hand.dof))
        out = np.empty((len(x), self.hand.dof))
        for i, tips in enumerate(x):
            self._reset(None if q_init is None else q_init[i])
            out[i] = self.step(tips)
        return out

    __call__ = retarget
