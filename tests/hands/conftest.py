"""Shared fixtures: the seven built-in hands (loaded once) and writers for small spec / URDF files."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml

from lerobot_anydexrt.hands import builtin_hands, load_hand

# The test data (tests/conftest.py points ANYDEXRT_HAND_DIR at ../shared/hands unless it is set).
SHARED_HANDS = Path(os.environ["ANYDEXRT_HAND_DIR"]).resolve()

# A small hand whose joints exercise the URDF corner cases: a mimic of a mimic (middle), joints
# without <axis> (ring: the URDF default is x), a continuous joint (ring), a mimic with an offset
# (index) and 2-DoF knuckles with coincident joint origins (index abduction + MCP; the whole thumb).
TOY_URDF = """<?xml version="1.0"?>
<robot name="toy">
  <link name="palm"/>
  {links}
  <joint name="thumb_cmc" type="revolute"><parent link="palm"/><child link="thumb_1"/>
    <origin xyz="0 0.04 0.02" rpy="-0.8 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="1.2"/></joint>
  <joint name="thumb_ip" type="revolute"><parent link="thumb_1"/><child link="thumb_2"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.2" upper="1.4"/></joint>
  <joint name="thumb_tip_joint" type="fixed"><parent link="thumb_2"/><child link="thumb_tip"/>
    <origin xyz="0 0 0.07"/></joint>

  <joint name="index_abd" type="revolute"><parent link="palm"/><child link="index_0"/>
    <origin xyz="0 0.02 0.08"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="0.3"/></joint>
  <joint name="index_mcp" type="revolute"><parent link="index_0"/><child link="index_1"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.3" upper="1.5"/></joint>
  <joint name="index_pip" type="revolute"><parent link="index_1"/><child link="index_2"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 1 0"/><limit lower="-0.2" upper="1.6"/></joint>
  <joint name="index_dip" type="revolute"><parent link="index_2"/><child link="index_3"/>
    <origin xyz="0 0 0.03"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="1.6"/>
    <mimic joint="index_pip" multiplier="0.5" offset="0.1"/></joint>
  <joint name="index_tip_joint" type="fixed"><parent link="index_3"/><child link="index_tip"/>
    <origin xyz="0 0 0.02"/></joint>

  <joint name="middle_mcp" type="revolute"><parent link="palm"/><child link="middle_1"/>
    <origin xyz="0 0 0.085"/><axis xyz="0 1 0"/><limit lower="-0.3" upper="1.5"/></joint>
  <joint name="middle_pip" type="revolute"><parent link="middle_1"/><child link="middle_2"/>
    <origin xyz="0 0 0.045"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="2.0"/>
    <mimic joint="middle_mcp" multiplier="1.2"/></joint>
  <joint name="middle_dip" type="revolute"><parent link="middle_2"/><child link="middle_3"/>
    <origin xyz="0 0 0.03"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="2.0"/>
    <mimic joint="middle_pip" multiplier="0.5" offset="0.05"/></joint>
  <joint name="middle_tip_joint" type="fixed"><parent link="middle_3"/><child link="middle_tip"/>
    <origin xyz="0 0 0.02"/></joint>

  <joint name="ring_mcp" type="revolute"><parent link="palm"/><child link="ring_1"/>
    <origin xyz="0 -0.02 0.08" rpy="0 0 1.5707963"/><limit lower="-0.3" upper="1.5"/></joint>
  <joint name="ring_pip" type="continuous"><parent link="ring_1"/><child link="ring_2"/>
    <origin xyz="0 0 0.04"/></joint>
  <joint name="ring_tip_joint" type="fixed"><parent link="ring_2"/><child link="ring_tip"/>
    <origin xyz="0 0 0.03"/></joint>
</robot>
""".format(
    links="\n  ".join(
        f'<link name="{name}"/>'
        for name in [
            "thumb_1",
            "thumb_2",
            "thumb_tip",
            "index_0",
            "index_1",
            "index_2",
            "index_3",
            "index_tip",
            "middle_1",
            "middle_2",
            "middle_3",
            "middle_tip",
            "ring_1",
            "ring_2",
            "ring_tip",
        ]
    )
)

TOY_SPEC = {
    "name": "toy",
    "urdf": "toy.urdf",
    "root_link": "palm",
    "fingers": {f: {"tip_link": f"{f}_tip"} for f in ("thumb", "index", "middle", "ring")},
}


@pytest.fixture(scope="session")
def hands():
    """name -> HandModel for every built-in hand."""
    return {name: load_hand(name) for name in builtin_hands()}


@pytest.fixture
def write_spec(tmp_path):
    """Write a spec dict (and optionally URDF text next to it as toy.urdf); returns the spec path."""

    def write(spec: dict, urdf: str | None = None, name: str = "spec.yaml") -> Path:
        if urdf is not None:
            (tmp_path / "toy.urdf").write_text(urdf)
        path = tmp_path / name
        path.write_text(yaml.safe_dump(spec))
        return path

    return write
