"""The slice of a URDF a hand model needs: joint tree, axes, limits, mimic tags, with clear errors.

pytorch-kinematics does the forward kinematics, but it ignores `<mimic>` and fails on bad files with
tracebacks; reading the XML here first lets every problem name the file and the element, and lets the
model keep only the links between the root and the fingertips. yourdfpy is no substitute: it accepts
files the model cannot use and follows no mimic chains (docs/decisions.md, "URDF reading").
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from lerobot_anydexrt.errors import HandSpecError

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_TYPES = (*MOVABLE_TYPES, "fixed")


@dataclass(frozen=True)
class Mimic:
    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    axis: tuple[float, float, float]  # unit vector in the joint (child) frame
    mimic: Mimic | None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES


@dataclass(frozen=True)
class MimicMap:
    """A mimic joint resolved to the actuated joint that drives it: q = multiplier * q_master + offset."""

    master: str
    multiplier: float
    offset: float


class UrdfTree:
    """Joints and links of one URDF file, indexed for walking from a link up to the root."""

    def __init__(self, text: str, path: Path):
        self.path = path
        self.text = text
        try:
            self._root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise HandSpecError(f"URDF {path} does not parse as XML ({exc}); fix or replace the file.") from None
        if self._root.tag != "robot":
            raise HandSpecError(
                f"URDF {path} has root element <{self._root.tag}>, not <robot>; point the spec at a URDF file."
            )
        self.links: set[str] = set()
        for link in self._root.findall("link"):
            name = self._attr(link, "name", "<link>")
            if name in self.links:
                raise HandSpecError(f"URDF {path} defines link '{name}' twice; rename one of them.")
            self.links.add(name)
        self.joints: dict[str, UrdfJoint] = {}
        self.joint_of_child: dict[str, UrdfJoint] = {}
        for element in self._root.findall("joint"):
            joint = self._parse_joint(element)
            if joint.name in self.joints:
                raise HandSpecError(f"URDF {path} defines joint '{joint.name}' twice; rename one of them.")
            if joint.child in self.joint_of_child:
                raise HandSpecError(
                    f"URDF {path}: link '{joint.child}' is the child of two joints; a URDF must be a tree."
                )
            self.joints[joint.name] = joint
            self.joint_of_child[joint.child] = joint
        for joint in self.joints.values():
            if joint.mimic is not None and joint.mimic.joint not in self.joints:
                raise HandSpecError(
                    f"URDF {path}: joint '{joint.name}' mimics unknown joint '{joint.mimic.joint}'; fix its <mimic "
                    "joint=...>."
                )

    def _attr(self, element: ET.Element, key: str, where: str) -> str:
        value = element.get(key)
        if not value:
            raise HandSpecError(f"URDF {self.path}: {where} has no '{key}' attribute; add it.")
        return value

    def _float(self, element: ET.Element, key: str, where: str, default: float | None = None) -> float:
        value = element.get(key)
        if value is None and default is not None:
            return default
        try:
            return float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise HandSpecError(f"URDF {self.path}: {where} has {key}={value!r}, expected a number.") from None

    def _parse_joint(self, element: ET.Element) -> UrdfJoint:
        name = self._attr(element, "name", "a <joint>")
        where = f"joint '{name}'"
        jtype = self._attr(element, "type", where)
        if jtype not in SUPPORTED_TYPES:
            raise HandSpecError(
                f"URDF {self.path}: {where} has type '{jtype}', which a hand model cannot use; "
                f"use one of {', '.join(SUPPORTED_TYPES)}."
            )
        links = {}
        for tag in ("parent", "child"):
            sub = element.find(tag)
            if sub is None:
                raise HandSpecError(f'URDF {self.path}: {where} has no <{tag}>; add <{tag} link="..."/>.')
            links[tag] = self._attr(sub, "link", f"<{tag}> of {where}")
            if links[tag] not in self.links:
                raise HandSpecError(f"URDF {self.path}: {where} names {tag} link '{links[tag]}', which is not defined.")
        origin = element.find("origin")
        if origin is not None:
            for key in ("xyz", "rpy"):
                self._triple(origin, key, f"<origin> of {where}")
        lower, upper = self._limits(element, name, jtype)
        axis = self._axis(element, where) if jtype != "fixed" else (0.0, 0.0, 0.0)
        mimic_el = element.find("mimic")
        mimic = None
        if mimic_el is not None:
            mimic = Mimic(
                joint=self._attr(mimic_el, "joint", f"<mimic> of {where}"),
                multiplier=self._float(mimic_el, "multiplier", f"<mimic> of {where}", 1.0),
                offset=self._float(mimic_el, "offset", f"<mimic> of {where}", 0.0),
            )
        return UrdfJoint(name, jtype, links["parent"], links["child"], lower, upper, axis, mimic)

    def _triple(self, element: ET.Element, key: str, where: str) -> tuple[float, float, float]:
        """Three numbers from an attribute such as xyz="0 0 1" (all zero when absent, as URDF says)."""
        text = element.get(key, "0 0 0")
        try:
            x, y, z = (float(v) for v in text.split())
        except ValueError:
            raise HandSpecError(f"URDF {self.path}: {where} has {key}={text!r}, expected three numbers.") from None
        return x, y, z

    def _axis(self, element: ET.Element, where: str) -> tuple[float, float, float]:
        axis_el = element.find("axis")
        if axis_el is None:
            return 1.0, 0.0, 0.0  # the URDF default
        axis = self._triple(axis_el, "xyz", f"<axis> of {where}")
        norm = math.sqrt(sum(v * v for v in axis))
        if norm == 0.0:
            raise HandSpecError(f"URDF {self.path}: <axis> of {where} is all zeros; give the joint a direction.")
        x, y, z = (v / norm for v in axis)
        return x, y, z

    def _limits(self, element: ET.Element, name: str, jtype: str) -> tuple[float, float]:
        if jtype == "fixed":
            return 0.0, 0.0
        limit = element.find("limit")
        if jtype == "continuous":
            if limit is not None and limit.get("lower") is not None and limit.get("upper") is not None:
                return self._float(limit, "lower", f"<limit> of joint '{name}'"), self._float(
                    limit, "upper", f"<limit> of joint '{name}'"
                )
            return -math.pi, math.pi
        if limit is None:
            raise HandSpecError(f"URDF {self.path}: {jtype} joint '{name}' has no <limit>; add lower and upper.")
        lower = self._float(limit, "lower", f"<limit> of joint '{name}'", 0.0)
        upper = self._float(limit, "upper", f"<limit> of joint '{name}'", 0.0)
        if not lower <= upper:
            raise HandSpecError(
                f"URDF {self.path}: joint '{name}' has lower limit {lower} above upper limit {upper}; swap them."
            )
        return lower, upper

    def path_joints(self, root_link: str, tip_link: str) -> list[UrdfJoint] | None:
        """Joints from `root_link` down to `tip_link`, root first; None when the tip does not descend from the root."""
        chain: list[UrdfJoint] = []
        link = tip_link
        while link != root_link:
            joint = self.joint_of_child.get(link)
            if joint is None or len(chain) > len(self.joints):  # reached the top, or a cycle
                return None
            chain.append(joint)
            link = joint.parent
        return chain[::-1]

    def resolve_mimic(self, name: str) -> MimicMap:
        """The actuated joint behind `name` (itself when it is not a mimic joint), following mimic chains."""
        multiplier, offset, seen = 1.0, 0.0, [name]
        joint = self.joints[name]
        while joint.mimic is not None:
            # q_joint = m * q_next + o, and q_next = m' * q_master + o' ...
            offset += multiplier * joint.mimic.offset
            multiplier *= joint.mimic.multiplier
            joint = self.joints[joint.mimic.joint]
            if joint.name in seen:
                raise HandSpecError(f"URDF {self.path}: mimic tags form a loop through joint '{joint.name}'; break it.")
            if not joint.movable:
                raise HandSpecError(
                    f"URDF {self.path}: joint '{seen[-1]}' mimics fixed joint '{joint.name}'; mimic a movable joint."
                )
            seen.append(joint.name)
        return MimicMap(joint.name, multiplier, offset)

    def pruned_xml(self, root_link: str, keep_joints: set[str]) -> str:
        """This URDF reduced to `keep_joints` and their links, rooted at `root_link` (what pytorch-kinematics needs)."""
        keep_links = {root_link} | {self.joints[j].child for j in keep_joints}
        robot = ET.Element("robot", {"name": self._root.get("name", "hand")})
        for element in self._root:
            if element.tag == "link" and element.get("name") in keep_links:
                robot.append(ET.Element("link", {"name": element.get("name")}))
            elif element.tag == "joint" and element.get("name") in keep_joints:
                joint = ET.SubElement(robot, "joint", dict(element.attrib))
                for sub in element:
                    if sub.tag in ("parent", "child", "origin"):  # limits and mimic stay with this parser
                        joint.append(sub)
                parsed = self.joints[element.get("name")]
                if parsed.movable:  # written out: pytorch-kinematics defaults a missing axis to z, URDF to x
                    ET.SubElement(joint, "axis", {"xyz": " ".join(repr(v) for v in parsed.axis)})
        return ET.tostring(robot, encoding="unicode")


def read_urdf(path: Path) -> UrdfTree:
    """Parse the URDF at `path`, raising HandSpecError when it is missing or malformed."""
    if not path.is_file():
        raise HandSpecError(
            f"URDF file {path} does not exist; fix the spec's `urdf:` entry or the hand-asset directory."
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise HandSpecError(f"URDF file {path} cannot be read ({exc}); check its permissions and encoding.") from None
    return UrdfTree(text, path)
