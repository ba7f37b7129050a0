"""Hand spec: the few facts about a robot hand that its URDF does not say (a small YAML file).

A spec names the URDF, the root link and each finger's tip link; actuated joints, per-finger joint
groups, mimic coupling and limits come from the URDF. Optional entries correct what cannot be read
from it: a fixed base rotation into the shared frame convention, joints to hold still (e.g. a wrist),
and per-finger overrides of the flexion / abduction joints, of the DIP/PIP coupling ratio and of how far
the human-like sampler abducts a finger.

```yaml
name: myhand
side: right                         # optional: right (default) or left
urdf_side: right                    # optional: the side the URDF models (default: `side`); the other side mirrors it
urdf: $ANYDEXRT_HAND_DIR/myhand/myhand_right_kinematics.urdf   # or relative to this file, or absolute
urdf_source: where to get the URDF when it is missing   # optional, shown in the error
root_link: palm
base_rotation: [0.0, 0.0, 0.0]      # optional rpy (rad), URDF root axes -> shared convention
fixed_joints: {wrist_joint: 0.0}    # optional: held at this value, excluded from the finger groups
fingers:
  thumb: {tip_link: thumb_tip}
  index: {tip_link: index_tip, tip_offset: [0, 0, 0.01], coupling: 0.667}
  middle: {tip_link: middle_tip, flexion_joints: [m1, m2, m3], abduction_joints: [m0]}
  ring: {tip_link: ring_tip, coupling: false, abduction_limit_deg: 20}   # or false: the URDF's range
  pinky: {tip_link: pinky_tip}      # 4-finger hands omit pinky
```
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from lerobot_anydexrt import settings
from lerobot_anydexrt.errors import HandSpecError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.sides import SIDES

# Human DIP flexion is about 2/3 of PIP flexion; the human-like sampler couples robot DIP joints so.
DEFAULT_DIP_PIP_RATIO = 2.0 / 3.0
# A human finger abducts about 20-30 degrees either way at the MCP; the human-like sampler and the lateral
# anchors keep a finger's (not the thumb's) abduction within this of neutral. LEAP's +-60 degree joints
# otherwise fill the table with sideways poses no operator makes (docs/decisions.md).
DEFAULT_ABDUCTION_LIMIT_DEG = 30.0
REQUIRED_FINGERS = FINGERS[:4]

_TOP_KEYS = {
    "name",
    "side",
    "urdf_side",
    "urdf",
    "urdf_source",
    "root_link",
    "fingers",
    "base_rotation",
    "fixed_joints",
}
_FINGER_KEYS = {"tip_link", "tip_offset", "flexion_joints", "abduction_joints", "coupling", "abduction_limit_deg"}
_HAND_DIR_VAR = re.compile(r"\$\{?" + settings.HAND_DIR_ENV + r"\}?")
_HAND_DIR_PREFIX = re.compile(_HAND_DIR_VAR.pattern + r"[/\\](?P<relative>.+)")


@dataclass(frozen=True)
class FingerSpec:
    """One finger: its tip link and the optional overrides of what is derived from the URDF."""

    tip_link: str
    tip_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    flexion_joints: tuple[str, ...] | None = None
    abduction_joints: tuple[str, ...] | None = None
    # DIP/PIP flexion ratio of the human-like sampler (None: DIP sampled independently).
    coupling: float | None = None
    # Largest abduction either side of neutral in human-like poses, degrees (None: the URDF's range).
    abduction_limit_deg: float | None = None


@dataclass(frozen=True)
class HandSpec:
    name: str
    urdf: Path
    root_link: str
    fingers: dict[str, FingerSpec]
    base_rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fixed_joints: dict[str, float] = field(default_factory=dict)
    source: Path | None = None
    # Where to get a URDF the package does not ship (its licence does not allow it).
    urdf_source: str | None = None
    # Which hand this is, and which hand the URDF models: a left hand without a left URDF is the mirror
    # image of the right one (`urdf_side: right`). `HandModel` reflects a left URDF into the shared
    # right-hand convention (`lerobot_anydexrt.sides`).
    side: str = "right"
    urdf_side: str = "right"

    @property
    def mirrors_urdf(self) -> bool:
        """Whether the hand is the mirror image of the hand its URDF models."""
        return self.side != self.urdf_side

    @property
    def finger_names(self) -> tuple[str, ...]:
        return tuple(self.fingers)

    def fingerprint(self) -> str:
        """Canonical JSON of everything that changes the model except file locations (for cache keys)."""
        data = asdict(self)
        data.pop("urdf")
        data.pop("source")
        data.pop("urdf_source")
        return json.dumps(data, sort_keys=True)

    def missing_urdf_message(self) -> str:
        """What to do when `urdf` does not exist: where to get it and how to point the package at it."""
        if self.urdf_source is None:
            env = settings.HAND_DIR_ENV
            return f"the URDF file does not exist; fix `urdf:` in the spec or the hand-asset directory ({env})."
        relative = f"{self.name}/{self.urdf.name}"
        return (
            f"the {self.name} URDF is not shipped with the package (its licence does not allow it): get it from "
            f"{self.urdf_source} and set {settings.HAND_DIR_ENV} (or --hand-dir) to the folder holding {relative}."
        )

    def mirrored(self, name: str) -> HandSpec:
        """The other hand, named `name`: the mirror image of this one, from the same URDF."""
        other = "left" if self.side == "right" else "right"
        return replace(self, name=name, side=other, source=None)

    @classmethod
    def from_yaml(cls, path: str | Path) -> HandSpec:
        path = Path(path).expanduser().resolve()
        if not path.is_file():
            raise HandSpecError(
                f"hand spec file {path} does not exist; pass a built-in hand name or an existing YAML file."
            )
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            raise HandSpecError(f"hand spec file {path} cannot be read ({exc}); check its permissions.") from None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            raise HandSpecError(f"hand spec file {path} is not valid YAML{where}; fix its syntax.") from None
        return cls.from_dict(data, path)

    @classmethod
    def from_dict(cls, data: Any, path: Path) -> HandSpec:
        """Validate a parsed spec; `path` is the spec file (relative URDF paths start from its folder)."""
        return _SpecReader(path).read(data)


class _SpecReader:
    """Validation of one spec file, so every message can name the file and the entry."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, message: str) -> HandSpecError:
        return HandSpecError(f"hand spec {self.path}: {message}")

    def read(self, data: Any) -> HandSpec:
        if not isinstance(data, dict):
            raise self.fail("expected a mapping with name, urdf, root_link and fingers at the top level.")
        self._no_unknown(data, _TOP_KEYS, "top level")
        for key in ("name", "urdf", "root_link", "fingers"):
            if key not in data:
                raise self.fail(f"missing required entry `{key}`; add it.")
        side = self._side(data.get("side", "right"), "side")
        return HandSpec(
            name=self._string(data["name"], "name"),
            urdf=self._urdf_path(self._string(data["urdf"], "urdf")),
            root_link=self._string(data["root_link"], "root_link"),
            fingers=self._fingers(data["fingers"]),
            base_rotation=self._vector(data.get("base_rotation", (0.0, 0.0, 0.0)), "base_rotation"),
            fixed_joints=self._fixed_joints(data.get("fixed_joints") or {}),
            source=self.path,
            urdf_source=self._string(data["urdf_source"], "urdf_source") if "urdf_source" in data else None,
            side=side,
            urdf_side=self._side(data.get("urdf_side", side), "urdf_side"),
        )

    def _no_unknown(self, data: dict, allowed: set[str], where: str) -> None:
        unknown = sorted(set(map(str, data)) - allowed)
        if unknown:
            raise self.fail(f"unknown entry `{unknown[0]}` at {where}; allowed: {', '.join(sorted(allowed))}.")

    def _string(self, value: Any, key: str) -> str:
        if not isinstance(value, (str, int)) or isinstance(value, bool) or str(value) == "":
            raise self.fail(f"`{key}` must be a non-empty string, got {value!r}.")
        return str(value)

    def _side(self, value: Any, key: str) -> str:
        if value not in SIDES:
            raise self.fail(f"`{key}` must be right or left, got {value!r}.")
        return value

    def _number(self, value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(f"`{key}` must be a finite number, got {value!r}.")
        return float(value)

    def _optional_number(self, value: Any, key: str, high: float, meaning: str) -> float | None:
        """A number in (0, high], or None for `false` / null (the setting switched off)."""
        if value is False or value is None:
            return None
        number = self._number(value, key)
        if not 0.0 < number <= high:
            raise self.fail(f"`{key}` is {meaning} in (0, {high:g}], got {number:g}; or use false.")
        return number

    def _vector(self, value: Any, key: str) -> tuple[float, float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise self.fail(f"`{key}` must be a list of three numbers [x, y, z], got {value!r}.")
        x, y, z = (self._number(v, key) for v in value)
        return x, y, z

    def _names(self, value: Any, key: str) -> tuple[str, ...]:
        if not isinstance(value, (list, tuple)):
            raise self.fail(f"`{key}` must be a list of joint names, got {value!r}.")
        return tuple(self._string(v, key) for v in value)

    def _urdf_path(self, value: str) -> Path:
        prefixed = _HAND_DIR_PREFIX.fullmatch(value)
        if prefixed:  # the hand-asset directory, else the copy shipped with the package
            return settings.resolve_hand_asset(prefixed["relative"])
        if _HAND_DIR_VAR.search(value):
            raise self.fail(
                f"`urdf` may use ${settings.HAND_DIR_ENV} only at its start, as ${settings.HAND_DIR_ENV}/..."
            )
        value = os.path.expandvars(value)
        if "$" in value:
            raise self.fail(
                f"`urdf` {value!r} uses an environment variable that is not set; set it or write the path out."
            )
        urdf = Path(value).expanduser()
        return urdf if urdf.is_absolute() else (self.path.parent / urdf).resolve()

    def _fingers(self, value: Any) -> dict[str, FingerSpec]:
        if not isinstance(value, dict):
            raise self.fail("`fingers` must map finger names (thumb, index, middle, ring, pinky) to {tip_link: ...}.")
        self._no_unknown(value, set(FINGERS), "fingers")
        for finger in REQUIRED_FINGERS:
            if finger not in value:
                raise self.fail(f"`fingers` has no `{finger}`; every hand needs thumb, index, middle and ring.")
        return {finger: self._finger(finger, value[finger]) for finger in FINGERS if finger in value}

    def _finger(self, finger: str, value: Any) -> FingerSpec:
        key = f"fingers.{finger}"
        if not isinstance(value, dict) or "tip_link" not in value:
            raise self.fail(f"`{key}` must be a mapping with at least `tip_link`, got {value!r}.")
        self._no_unknown(value, _FINGER_KEYS, key)
        default_coupling = None if finger == "thumb" else DEFAULT_DIP_PIP_RATIO
        coupling = self._optional_number(
            value.get("coupling", default_coupling), f"{key}.coupling", 2.0, "a DIP/PIP flexion ratio"
        )
        default_limit = None if finger == "thumb" else DEFAULT_ABDUCTION_LIMIT_DEG
        limit = self._optional_number(
            value.get("abduction_limit_deg", default_limit),
            f"{key}.abduction_limit_deg",
            180.0,
            "degrees either side of neutral",
        )
        optional = lambda k: self._names(value[k], f"{key}.{k}") if value.get(k) is not None else None  # noqa: E731
        return FingerSpec(
            tip_link=self._string(value["tip_link"], f"{key}.tip_link"),
            tip_offset=self._vector(value.get("tip_offset", (0.0, 0.0, 0.0)), f"{key}.tip_offset"),
            flexion_joints=optional("flexion_joints"),
            abduction_joints=optional("abduction_joints"),
            coupling=coupling,
            abduction_limit_deg=limit,
        )

    def _fixed_joints(self, value: Any) -> dict[str, float]:
        if not isinstance(value, dict):
            raise self.fail(f"`fixed_joints` must map joint names to values, got {value!r}.")
        return {self._string(k, "fixed_joints"): self._number(v, f"fixed_joints.{k}") for k, v in value.items()}
