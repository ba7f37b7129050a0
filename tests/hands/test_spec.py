"""Hand specs and URDFs: valid files load; every kind of bad input is one HandSpecError naming the culprit."""

from __future__ import annotations

import copy

import pytest

from lerobot_anydexrt import settings
from lerobot_anydexrt.errors import AnyDexRTError, HandSpecError
from lerobot_anydexrt.hands import HandSpec, load_hand, load_spec
from lerobot_anydexrt.hands.spec import DEFAULT_ABDUCTION_LIMIT_DEG, DEFAULT_DIP_PIP_RATIO

from .conftest import SHARED_HANDS, TOY_SPEC, TOY_URDF


def _spec(**changes) -> dict:
    spec = copy.deepcopy(TOY_SPEC)
    spec.update(changes)
    return spec


def _one_sentence(exc: pytest.ExceptionInfo) -> str:
    message = str(exc.value)
    assert "\n" not in message and message.endswith(".")
    return message


def test_builtin_spec_reads_urdf_from_the_hand_asset_directory(tmp_path):
    spec = load_spec("wuji")
    assert spec.urdf.samefile(SHARED_HANDS / "wuji" / "wuji_right_kinematics.urdf")
    assert spec.finger_names == ("thumb", "index", "middle", "ring", "pinky")
    assert spec.fingers["index"].coupling == pytest.approx(DEFAULT_DIP_PIP_RATIO)
    assert spec.fingers["thumb"].coupling is None
    (tmp_path / "wuji").mkdir()
    (tmp_path / "wuji" / "wuji_right_kinematics.urdf").write_text(spec.urdf.read_text())
    settings.set_hand_asset_dir(tmp_path)
    try:
        assert load_spec("wuji").urdf == tmp_path / "wuji" / "wuji_right_kinematics.urdf"
    finally:
        settings.set_hand_asset_dir(None)


def test_relative_hand_asset_directory_is_relative_to_the_working_directory(monkeypatch):
    monkeypatch.chdir(SHARED_HANDS.parent)
    monkeypatch.setenv(settings.HAND_DIR_ENV, "hands")
    assert load_spec("leap").urdf == (SHARED_HANDS / "leap" / "leap_right_kinematics.urdf").resolve()


def test_relative_and_absolute_urdf_paths(write_spec, tmp_path):
    relative = load_spec(write_spec(_spec(), TOY_URDF))
    assert relative.urdf == tmp_path / "toy.urdf"
    absolute = load_spec(write_spec(_spec(urdf=str(tmp_path / "toy.urdf")), name="abs.yaml"))
    assert absolute.urdf == relative.urdf
    assert load_hand(absolute).dof == 8


def test_overrides_are_read(write_spec):
    fingers = copy.deepcopy(TOY_SPEC["fingers"])
    fingers["index"].update(
        tip_offset=[0, 0, 0.005],
        flexion_joints=["index_pip", "index_mcp"],
        abduction_joints=["index_abd"],
        coupling=0.5,
    )
    fingers["middle"].update(coupling=False, abduction_limit_deg=False)
    fingers["ring"]["abduction_limit_deg"] = 15
    spec = load_spec(write_spec(_spec(fingers=fingers, base_rotation=[0, 0, 0.1], fixed_joints={"ring_pip": 0.0})))
    index = spec.fingers["index"]
    assert index.tip_offset == (0.0, 0.0, 0.005) and index.flexion_joints == ("index_pip", "index_mcp")
    assert index.abduction_joints == ("index_abd",) and index.coupling == 0.5
    assert spec.fingers["middle"].coupling is None and spec.fingers["middle"].abduction_limit_deg is None
    assert spec.fingers["ring"].abduction_limit_deg == 15.0
    assert (
        spec.fingers["thumb"].abduction_limit_deg is None and index.abduction_limit_deg == DEFAULT_ABDUCTION_LIMIT_DEG
    )
    assert spec.base_rotation == (0.0, 0.0, 0.1) and spec.fixed_joints == {"ring_pip": 0.0}


def test_fingerprint_ignores_file_locations_but_not_content(write_spec, tmp_path):
    a = load_spec(write_spec(_spec(), TOY_URDF))
    b = load_spec(write_spec(_spec(urdf=str(tmp_path / "toy.urdf")), name="b.yaml"))
    c = load_spec(write_spec(_spec(base_rotation=[0, 0, 0.2]), name="c.yaml"))
    assert a.fingerprint() == b.fingerprint() != c.fingerprint()


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"root_link": None}, "root_link"),
        ({"colour": "red"}, "colour"),
        ({"fingers": {"thumb": {"tip_link": "thumb_tip"}}}, "index"),
        ({"fingers": {**TOY_SPEC["fingers"], "toe": {"tip_link": "x"}}}, "toe"),
        ({"fingers": {**TOY_SPEC["fingers"], "index": "index_tip"}}, "fingers.index"),
        (
            {"fingers": {**TOY_SPEC["fingers"], "index": {"tip_link": "index_tip", "tip_offset": [0, 1]}}},
            "fingers.index.tip_offset",
        ),
        (
            {"fingers": {**TOY_SPEC["fingers"], "index": {"tip_link": "index_tip", "coupling": 5}}},
            "fingers.index.coupling",
        ),
        (
            {"fingers": {**TOY_SPEC["fingers"], "index": {"tip_link": "index_tip", "abduction_limit_deg": -5}}},
            "fingers.index.abduction_limit_deg",
        ),
        ({"base_rotation": "up"}, "base_rotation"),
        ({"fixed_joints": {"ring_pip": "zero"}}, "fixed_joints.ring_pip"),
        ({"urdf": "$NO_SUCH_VARIABLE_ANYDEXRT/toy.urdf"}, "urdf"),
    ],
)
def test_malformed_specs_name_the_entry(write_spec, changes, named):
    spec = _spec(**changes)
    spec = {k: v for k, v in spec.items() if v is not None}
    path = write_spec(spec, TOY_URDF)
    with pytest.raises(HandSpecError) as exc:
        load_spec(path)
    message = _one_sentence(exc)
    assert named in message and str(path) in message


def test_yaml_syntax_error_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(HandSpecError, match=r"bad\.yaml is not valid YAML at line"):
        load_spec(bad)
    with pytest.raises(HandSpecError, match=r"missing\.yaml does not exist"):
        load_spec(tmp_path / "missing.yaml")
    with pytest.raises(HandSpecError, match=r"unknown hand 'wujii'.*wuji"):
        load_hand("wujii")


@pytest.mark.parametrize("hand", ["wuji", "ability", "allegro", "leap", "shadow"])
def test_redistributable_hands_load_from_the_package_without_a_hand_directory(monkeypatch, hand):
    monkeypatch.delenv(settings.HAND_DIR_ENV)
    spec = load_spec(hand)
    assert spec.urdf.is_relative_to(settings.PACKAGED_HAND_DIR)
    assert spec.urdf.read_bytes() == (SHARED_HANDS / hand / spec.urdf.name).read_bytes()
    assert any(p.name.startswith("LICENSE") for p in spec.urdf.parent.iterdir())
    assert load_hand(spec).dof > 0


@pytest.mark.parametrize("hand", ["inspire", "xhand"])
def test_hands_not_shipped_say_where_to_get_them(monkeypatch, hand):
    monkeypatch.delenv(settings.HAND_DIR_ENV)
    with pytest.raises(HandSpecError) as exc:
        load_hand(hand)
    message = _one_sentence(exc)
    assert "not shipped with the package" in message and "github.com/" in message
    assert f"set ANYDEXRT_HAND_DIR (or --hand-dir) to the folder holding {hand}/{hand}_right_kinematics.urdf" in message


def test_empty_hand_asset_directory_falls_back_to_the_packaged_copy(tmp_path):
    settings.set_hand_asset_dir(tmp_path)
    try:
        assert load_spec("leap").urdf == settings.PACKAGED_HAND_DIR / "leap" / "leap_right_kinematics.urdf"
        with pytest.raises(HandSpecError, match=r"inspire_right_kinematics\.urdf\): the inspire URDF is not shipped"):
            load_hand("inspire")
    finally:
        settings.set_hand_asset_dir(None)


@pytest.mark.parametrize(
    ("spec_changes", "urdf", "named"),
    [
        ({"root_link": "wrist"}, TOY_URDF, "root_link 'wrist'"),
        (
            {"fingers": {**TOY_SPEC["fingers"], "ring": {"tip_link": "ring_tipp"}}},
            TOY_URDF,
            "fingers.ring.tip_link 'ring_tipp'",
        ),
        ({"root_link": "index_1"}, TOY_URDF, "does not reach root link 'index_1'"),
        ({"fingers": {**TOY_SPEC["fingers"], "ring": {"tip_link": "index_0"}}}, TOY_URDF, "tip of finger 'ring'"),
        ({"fixed_joints": {"elbow": 0.0}}, TOY_URDF, "fixed_joints names 'elbow'"),
        ({"fixed_joints": {"index_mcp": 3.0}}, TOY_URDF, "fixed_joints.index_mcp"),
        ({}, "<robot name='x'><link name='palm'/>", "does not parse as XML"),
        ({}, "<model/>", "<model>"),
        ({}, TOY_URDF.replace('joint="middle_mcp"', 'joint="middle_mpc"'), "mimics unknown joint 'middle_mpc'"),
        ({}, TOY_URDF.replace('name="ring_mcp" type="revolute"', 'name="ring_mcp" type="floating"'), "type 'floating'"),
        ({}, TOY_URDF.replace('<child link="ring_2"/>', '<child link="ring_22"/>'), "child link 'ring_22'"),
        ({}, TOY_URDF.replace('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>'), "<axis> of joint 'thumb_ip'"),
        (
            {},
            TOY_URDF.replace('<origin xyz="0 0 0.045"/>', '<origin xyz="0 0 4.5cm"/>'),
            "<origin> of joint 'middle_pip'",
        ),
        (
            {},
            TOY_URDF.replace('lower="-0.3" upper="0.3"', 'lower="0.3" upper="-0.3"'),
            "joint 'index_abd' has lower limit",
        ),
        ({}, TOY_URDF.replace('<limit lower="0" upper="1.2"/>', ""), "joint 'thumb_cmc' has no <limit>"),
    ],
)
def test_bad_urdfs_and_links_name_the_file_and_element(write_spec, tmp_path, spec_changes, urdf, named):
    path = write_spec(_spec(**spec_changes), urdf)
    with pytest.raises(HandSpecError) as exc:
        load_hand(path)
    message = _one_sentence(exc)
    assert named in message
    assert str(tmp_path / "toy.urdf") in message or str(path) in message


def test_spec_errors_are_anydexrt_errors():
    assert issubclass(HandSpecError, AnyDexRTError)
    spec = HandSpec.from_dict(copy.deepcopy(TOY_SPEC), SHARED_HANDS / "nowhere.yaml")
    with pytest.raises(HandSpecError, match=r"toy\.urdf\): the URDF file does not exist"):
        load_hand(spec)
