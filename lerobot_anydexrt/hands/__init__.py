"""Robot hand models: a YAML spec plus a URDF give batched fingertip kinematics, joint roles and samples.

`load_hand("wuji")` loads a built-in hand (specs in `specs/`, URDFs under the hand-asset directory);
`load_hand("path/to/myhand.yaml")` loads a user's own hand from its spec. `<hand>_left` is a built-in
left spec when one ships (`wuji_left`), else the mirror image of the right hand `<hand>`
(`hand_for_side` picks the hand of a side).
"""

from __future__ import annotations

from pathlib import Path

from lerobot_anydexrt.errors import HandSpecError
from lerobot_anydexrt.hands.model import HandModel
from lerobot_anydexrt.hands.spec import FingerSpec, HandSpec

SPEC_DIR = Path(__file__).parent / "specs"

__all__ = [
    "FingerSpec",
    "HandModel",
    "HandSpec",
    "builtin_hands",
    "check_hand_choice",
    "hand_for_side",
    "load_hand",
    "load_spec",
]
LEFT_SUFFIX = "_left"
# `<hand>_left_mirror`: the right hand mirrored even where a left spec ships (to compare the two).
MIRROR_SUFFIX = "_left_mirror"


def builtin_hands(side: str | None = None) -> tuple[str, ...]:
    """Names of the hands with a spec shipped in this package (of one `side` when given)."""
    names = sorted(p.stem for p in SPEC_DIR.glob("*.yaml"))
    return tuple(n for n in names if side is None or HandSpec.from_yaml(SPEC_DIR / f"{n}.yaml").side == side)


def check_hand_choice(value: str | Path, flag: str) -> None:
    """Raise unless `value` names a built-in hand or an existing spec file (a config check; loads nothing)."""
    name = str(value)
    mirrored = any(name.removesuffix(suffix) in builtin_hands("right") for suffix in (MIRROR_SUFFIX, LEFT_SUFFIX))
    if name in builtin_hands() or mirrored or Path(value).expanduser().is_file():
        return
    raise HandSpecError(
        f"{flag}={str(value)!r} is neither a built-in hand ({', '.join(builtin_hands())}) nor a hand spec file; "
        "pick one of those or give the path of your spec YAML."
    )


def load_spec(name_or_spec_path: str | Path) -> HandSpec:
    """The spec of a built-in hand name or of a spec YAML file."""
    if isinstance(name_or_spec_path, str) and name_or_spec_path in builtin_hands():
        return HandSpec.from_yaml(SPEC_DIR / f"{name_or_spec_path}.yaml")
    for suffix in (MIRROR_SUFFIX, LEFT_SUFFIX):
        if isinstance(name_or_spec_path, str) and name_or_spec_path.removesuffix(suffix) in builtin_hands():
            right = HandSpec.from_yaml(SPEC_DIR / f"{name_or_spec_path.removesuffix(suffix)}.yaml")
            if right.side == "right":
                return right.mirrored(name_or_spec_path)
    path = Path(name_or_spec_path).expanduser()
    if path.is_file() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return HandSpec.from_yaml(path)
    raise HandSpecError(
        f"unknown hand '{name_or_spec_path}'; use a built-in hand ({', '.join(builtin_hands())}) or a path to a spec "
        "YAML file."
    )


def load_hand(name_or_spec_path: str | Path | HandSpec) -> HandModel:
    """The hand model of a built-in hand name, a spec YAML file or a `HandSpec`."""
    spec = name_or_spec_path if isinstance(name_or_spec_path, HandSpec) else load_spec(name_or_spec_path)
    return HandModel(spec)


def hand_for_side(name_or_spec_path: str, side: str, where: str) -> str:
    """What to load for a `side` hand: a built-in right hand's name with side left gives `<name>_left`;
    a spec of the other side is a `SideError` naming the setting `where`."""
    from lerobot_anydexrt.sides import check_same_side, check_side

    check_side(side, where)
    spec = load_spec(name_or_spec_path)
    builtin = isinstance(name_or_spec_path, str) and spec.source is not None and spec.source.parent == SPEC_DIR
    if side == "left" and spec.side == "right" and builtin:
        name_or_spec_path = spec.name + LEFT_SUFFIX
        spec = load_spec(name_or_spec_path)
    check_same_side({where: side, f"hand {spec.name}": spec.side})
    return name_or_spec_path
