"""Robot files: the default robot's numbers, Solo-12's URDF robot file, and bad input
failing at load.

Bad DH files are made by loading config/robots/default.yaml, mutating a copy and parsing it (or
writing it to a temporary file).  The copy is a JSON round trip rather than copy.deepcopy:
the file's legs share their dh/links lists through a YAML anchor, and deepcopy would keep that
sharing, so a change meant for one leg would show up in all of them.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from quad_gait_planner.model import robot_file as robot_spec
from quad_gait_planner.model.dh_robot import build_dh_robot
from quad_gait_planner.model.robot_model import ROBOT_NAMES, load_robot
from quad_gait_planner.model.robot_file import LEG_NAMES, ROBOTS_DIR, RobotSpecError

DEFAULT_FILE = ROBOTS_DIR / "default.yaml"


def _raw() -> dict:
    """The default robot file as plain, unshared Python data."""
    return json.loads(json.dumps(yaml.safe_load(DEFAULT_FILE.read_text())))


def _standing_points(robot):
    """World positions of the haa joints (hips) and feet in the standing configuration."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    hips = np.array([data.oMi[ids[0]].translation for ids in robot.leg_joint_ids])
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    return hips, feet, data


# --- the default robot ----------------------------------------------------------------------


def test_default_file_masses(default_robot) -> None:
    spec = robot_spec.load_dh_robot(DEFAULT_FILE)
    assert spec.name == "default"
    assert [leg.name for leg in spec.legs] == list(LEG_NAMES)
    assert spec.body.mass == pytest.approx(24.0, abs=1e-12)
    spec_total = spec.body.mass + sum(link.mass for leg in spec.legs for link in leg.links)
    assert spec_total == pytest.approx(30.0, abs=1e-12)
    # The pinocchio model carries the same masses: body on the root joint, links on the legs.
    assert default_robot.total_mass == pytest.approx(30.0, abs=1e-12)
    root = default_robot.model.getJointId("root_joint")
    assert default_robot.model.inertias[root].mass == pytest.approx(24.0, abs=1e-12)


def test_default_standing_pose(default_robot) -> None:
    hips, feet, data = _standing_points(default_robot)
    # COM height from pinocchio, and independently as the mass-weighted mean of the link COMs.
    assert 0.26 <= default_robot.standing_com_height() <= 0.28
    model = default_robot.model
    weighted = sum(
        model.inertias[j].mass * data.oMi[j].act(model.inertias[j].lever)
        for j in range(1, model.njoints)
    )
    assert weighted[2] / 30.0 == pytest.approx(default_robot.standing_com_height(), abs=1e-12)
    # Feet on the ground, directly below the hips, at y = +-0.25 m (lf, rf, lh, rh).
    np.testing.assert_allclose(feet[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(feet[:, :2], hips[:, :2], atol=1e-12)
    np.testing.assert_allclose(feet[:, 1], [0.25, -0.25, 0.25, -0.25], atol=1e-12)
    np.testing.assert_allclose(feet[:, 0], [0.25, 0.25, -0.25, -0.25], atol=1e-12)
    assert np.all(hips[:, 2] > 0.25)  # the body stands above the feet
    # The base is level and at the origin in x, y.
    np.testing.assert_allclose(default_robot.q_standing[:2], 0.0, atol=0.0)
    np.testing.assert_allclose(default_robot.q_standing[3:7], [0, 0, 0, 1], atol=0.0)


def test_default_model_matches_file(default_robot) -> None:
    assert default_robot.model.nq == 19 and default_robot.model.nv == 18
    assert default_robot.joint_names == tuple(
        f"{leg}_{kind}" for leg in LEG_NAMES for kind in ("haa", "hfe", "kfe")
    )
    raw = _raw()
    for index, leg in enumerate(LEG_NAMES):
        np.testing.assert_array_equal(
            default_robot.lower_limit[3 * index : 3 * index + 3], raw["legs"][leg]["lower_limit"]
        )
        np.testing.assert_array_equal(
            default_robot.upper_limit[3 * index : 3 * index + 3], raw["legs"][leg]["upper_limit"]
        )
        np.testing.assert_array_equal(
            default_robot.q_standing[default_robot.leg_q_indices(index)],
            raw["legs"][leg]["standing"],
        )


# --- bad input fails at load, naming the field -------------------------------------------


def _negative_mass(raw):
    raw["legs"]["lf"]["links"][1]["mass"] = -0.6


def _not_positive_definite(raw):
    raw["legs"]["lh"]["links"][2]["inertia"] = [[0.001, 0, 0], [0, -0.001, 0], [0, 0, 0.001]]


def _not_symmetric(raw):
    raw["body"]["inertia"] = [[0.765, 0.1, 0.0], [0.0, 0.765, 0.0], [0.0, 0.0, 1.44]]


def _short_dh_row(raw):
    raw["legs"]["rf"]["dh"][0] = [0.0, 0.0, 0.0]


def _missing_body_mass(raw):
    del raw["body"]["mass"]


def _missing_leg(raw):
    del raw["legs"]["rh"]


def _standing_outside_limits(raw):
    raw["legs"]["lf"]["standing"] = [0.0, 0.63, 0.5]  # kfe upper limit is -0.05


def _limits_inverted(raw):
    raw["legs"]["lh"]["lower_limit"] = [0.6, -1.7, 0.05]  # haa lower above its upper (0.6)


def _nonfinite_mount(raw):
    raw["legs"]["rh"]["mount"]["xyz"] = [-0.25, float("nan"), 0.0]


def _mass_is_bool(raw):
    raw["body"]["mass"] = True  # bool is an int in Python, but not a mass


def _number_as_text(raw):
    raw["legs"]["rf"]["standing"][1] = "0.63"


def _misspelt_leg_key(raw):
    raw["legs"]["lh"]["lower_limits"] = raw["legs"]["lh"].pop("lower_limit")


def _misspelt_top_key(raw):
    raw["bdy"] = raw.pop("body")


def _tiny_body(raw):
    raw["body"]["mass"] = 1e-300


def _huge_body(raw):
    raw["body"]["mass"] = 1e308


def _zero_thigh(raw):
    raw["legs"]["lf"]["dh"][1] = [0.0, 0.0, 0.0, 0.0]


def _zero_shank(raw):
    raw["legs"]["rh"]["dh"][2] = [0.0, 0.0, 0.0, 0.0]


def _long_dh_row(raw):
    raw["legs"]["lh"]["dh"][0][1] = 11.0


def _far_com(raw):
    raw["legs"]["rf"]["links"][0]["com"] = [0.0, 0.0, -1e6]


def _far_mount(raw):
    raw["legs"]["lf"]["mount"]["xyz"][0] = 1e308


def _huge_inertia(raw):
    raw["body"]["inertia"] = [[1e300, 0, 0], [0, 1e300, 0], [0, 0, 1e300]]


def _tiny_inertia(raw):
    raw["body"]["inertia"] = [[1e-300, 0, 0], [0, 1e-300, 0], [0, 0, 1e-300]]


def _huge_int(raw):
    raw["body"]["mass"] = 10**400


def _big_foot(raw):
    raw["foot_radius"] = 5.0


def _negative_command_speed(raw):
    raw["command"]["speed"] = -0.05


def _command_without_height(raw):
    del raw["command"]["height"]


BAD_INPUTS = [
    pytest.param(
        _negative_mass,
        r"legs\.lf\.links\[1\]\.mass",
        "within [0.001, 10000] kg",
        id="negative-mass",
    ),
    pytest.param(
        _not_positive_definite,
        r"legs\.lh\.links\[2\]\.inertia",
        "positive definite",
        id="inertia-not-pd",
    ),
    pytest.param(_not_symmetric, r"^body\.inertia", "symmetric", id="inertia-not-symmetric"),
    pytest.param(_short_dh_row, r"legs\.rf\.dh\[0\]", "4 numbers", id="dh-row-length"),
    pytest.param(_missing_body_mass, r"^body\.mass", "missing", id="missing-body-mass"),
    pytest.param(_missing_leg, r"^legs:", "['lf', 'lh', 'rf']", id="missing-leg"),
    pytest.param(_standing_outside_limits, r"legs\.lf\.standing", "limits", id="standing-outside"),
    pytest.param(_limits_inverted, r"legs\.lh\.lower_limit", "upper_limit", id="limits-inverted"),
    pytest.param(_nonfinite_mount, r"legs\.rh\.mount\.xyz", "finite", id="mount-nan"),
    pytest.param(
        _mass_is_bool, r"^body\.mass", "expected a number, got True (bool)", id="mass-bool"
    ),
    pytest.param(
        _number_as_text, r"legs\.rf\.standing\[1\]", "got '0.63' (str)", id="number-as-text"
    ),
    pytest.param(
        _misspelt_leg_key,
        r"legs\.lh\.lower_limits",
        "did you mean 'lower_limit'?",
        id="unknown-leg-key",
    ),
    pytest.param(_misspelt_top_key, r"^bdy", "did you mean 'body'?", id="unknown-top-key"),
    pytest.param(_tiny_body, r"^body\.mass", "within [0.001, 10000] kg", id="body-mass-1e-300"),
    pytest.param(_huge_body, r"^body\.mass", "within [0.001, 10000] kg", id="body-mass-1e308"),
    pytest.param(
        _zero_thigh, r"legs\.lf\.dh\[1\]", "thigh length sqrt(d^2 + a^2)", id="zero-thigh"
    ),
    pytest.param(
        _zero_shank, r"legs\.rh\.dh\[2\]", "shank length sqrt(d^2 + a^2)", id="zero-shank"
    ),
    pytest.param(_long_dh_row, r"legs\.lh\.dh\[0\]\.d", "within [-10, 10] m", id="dh-d-long"),
    pytest.param(_far_com, r"legs\.rf\.links\[0\]\.com\[2\]", "within [-10, 10] m", id="far-com"),
    pytest.param(_far_mount, r"legs\.lf\.mount\.xyz\[0\]", "within", id="far-mount"),
    pytest.param(_huge_inertia, r"^body\.inertia\[0\]\[0\]", "kg m^2", id="huge-inertia"),
    pytest.param(_tiny_inertia, r"^body\.inertia", "principal moments", id="tiny-inertia"),
    pytest.param(_huge_int, r"^body\.mass", "finite", id="int-beyond-floats"),
    pytest.param(_big_foot, r"^foot_radius", "within [0, 1] m", id="foot-radius-big"),
    pytest.param(
        _negative_command_speed, r"^command\.speed", "must be positive", id="command-speed"
    ),
    pytest.param(_command_without_height, r"^command\.height", "missing", id="command-height"),
]


@pytest.mark.parametrize(("mutate", "field", "detail"), BAD_INPUTS)
def test_bad_input_fails_at_parse(mutate, field: str, detail: str) -> None:
    raw = _raw()
    mutate(raw)
    before = json.dumps(raw, sort_keys=True)
    result = None
    with pytest.raises(RobotSpecError) as caught:
        result = robot_spec.parse_dh_robot(raw)
    message = str(caught.value)
    assert re.search(field, message), message
    assert detail in message, message
    assert result is None  # nothing half-loaded: no value came back
    assert "\n" not in message  # one line
    assert json.dumps(raw, sort_keys=True) == before  # and the input was not touched
    # A valid load straight afterwards still works and gives the intact robot.
    spec = robot_spec.parse_dh_robot(_raw())
    assert spec.body.mass == 24.0 and len(spec.legs) == 4


@pytest.mark.parametrize(("mutate", "field", "detail"), BAD_INPUTS)
def test_bad_input_fails_from_file(tmp_path: Path, mutate, field: str, detail: str) -> None:
    raw = _raw()
    mutate(raw)
    path = tmp_path / "bad_robot.yaml"
    path.write_text(yaml.safe_dump(raw))
    for loader in (robot_spec.load_dh_robot, load_robot):
        result = None
        with pytest.raises(RobotSpecError) as caught:
            result = loader(path) if loader is robot_spec.load_dh_robot else loader(str(path))
        message = str(caught.value)
        # The file's name first, then the field, as parse_dh_robot names it.
        assert message.startswith("bad_robot.yaml: "), message
        assert re.search(field.replace("^", "^bad_robot\\.yaml: "), message), message
        assert detail in message and "\n" not in message, message
        assert result is None
    assert load_robot("default").total_mass == pytest.approx(30.0, abs=1e-12)


def test_valid_file_from_path_equals_default(tmp_path: Path, default_robot) -> None:
    path = tmp_path / "copy.yaml"
    path.write_text(yaml.safe_dump(_raw()))
    robot = load_robot(str(path))
    assert robot.name == "default"
    assert robot.joint_names == default_robot.joint_names
    np.testing.assert_array_equal(robot.q_standing, default_robot.q_standing)
    built = build_dh_robot(robot_spec.parse_dh_robot(_raw()))
    np.testing.assert_array_equal(built.q_standing, default_robot.q_standing)


def test_yaml_syntax_error_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("name: default\nbody: [unclosed\n")
    with pytest.raises(RobotSpecError, match="broken.yaml"):
        robot_spec.load_dh_robot(path)


def test_not_a_mapping() -> None:
    with pytest.raises(
        RobotSpecError, match=r"^expected a mapping of robot fields, got \[1, 2, 3\]"
    ):
        robot_spec.parse_dh_robot([1, 2, 3])


@pytest.mark.parametrize("name", ["solo13", "does_not_exist", "config/missing_robot.yaml"])
def test_unknown_robot_name(name: str) -> None:
    with pytest.raises(RobotSpecError) as caught:
        load_robot(name)
    message = str(caught.value)
    assert message.startswith("robot:"), message
    assert repr(name) in message, message


# --- the shipped robot files and where they are found ---------------------------------------


def test_robot_names_are_the_shipped_files() -> None:
    stems = tuple(sorted(path.stem for path in ROBOTS_DIR.glob("*.yaml")))
    assert ROBOT_NAMES == stems
    assert {"default", "solo12"} <= set(ROBOT_NAMES)
    for name in ROBOT_NAMES:  # a shipped robot is called what its file is called
        assert yaml.safe_load((ROBOTS_DIR / f"{name}.yaml").read_text())["name"] == name


def test_config_dir_in_the_source_tree_and_installed(tmp_path: Path) -> None:
    from ament_index_python.packages import get_package_share_directory

    source = Path(robot_spec.__file__).resolve().parents[2] / "config"
    assert robot_spec.CONFIG_DIR == source and robot_spec.ROBOTS_DIR == source / "robots"
    # A module file with no config folder beside its package: the installed share folder.
    installed = Path(get_package_share_directory("quad_gait_planner")) / "config"
    assert (
        robot_spec._find_config_dir(tmp_path / "site" / "quad_gait_planner" / "model" / "x.py")
        == installed
    )
    for name in ("default", "solo12"):
        assert (installed / "robots" / f"{name}.yaml").read_text() == (
            source / "robots" / f"{name}.yaml"
        ).read_text()


def test_default_command_is_the_files_or_scaled_from_the_standing_height(
    tmp_path: Path, default_robot
) -> None:
    assert default_robot.default_command == (0.2, 0.05, 0.05)
    raw = _raw()
    del raw["command"]
    raw["legs"]["lf"]["dh"][1][2] *= 1.5  # a taller robot: every thigh 1.5 x as long
    for leg in ("rf", "lh", "rh"):
        raw["legs"][leg]["dh"][1][2] = raw["legs"]["lf"]["dh"][1][2]
    path = tmp_path / "tall.yaml"
    path.write_text(yaml.safe_dump(raw))
    robot = load_robot(str(path))
    scale = robot.q_standing[2] / 0.29
    assert scale > 1.2
    length, height, speed = robot.default_command
    assert length == pytest.approx(0.2 * scale, abs=1e-3)
    assert height == pytest.approx(0.05 * scale, abs=1e-3)
    assert length / (4 * speed) == pytest.approx(scale**0.5, rel=1e-3)  # the step [s]


def test_foot_radius_lifts_the_standing_pose(tmp_path: Path, default_robot) -> None:
    raw = _raw()
    raw["foot_radius"] = 0.02
    path = tmp_path / "round_feet.yaml"
    path.write_text(yaml.safe_dump(raw))
    robot = load_robot(str(path))
    assert robot.foot_radius == 0.02 and default_robot.foot_radius == 0.0
    assert robot.q_standing[2] == pytest.approx(default_robot.q_standing[2] + 0.02, abs=1e-12)
    _, feet, _ = _standing_points(robot)
    np.testing.assert_allclose(feet[:, 2], 0.02, atol=1e-12)
    raw["foot_radius"] = -0.01
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(RobotSpecError, match=r"^round_feet\.yaml: foot_radius: must be 0"):
        load_robot(str(path))


# --- Solo-12: a URDF robot file ----------------------------------------------------------------

SOLO_FILE = ROBOTS_DIR / "solo12.yaml"


def _solo_copy(folder: Path, *replacements: tuple[str, str], name: str = "solo12.yaml") -> Path:
    """Solo-12's robot file in folder, each (old, new) replaced once (old must occur once)."""
    text = SOLO_FILE.read_text()
    for old, new in replacements:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = folder / name
    path.write_text(text)
    return path


def _without_legs() -> tuple[tuple[str, str], ...]:
    lines = [
        line
        for line in SOLO_FILE.read_text().splitlines(keepends=True)
        if line.startswith("legs:")
        or line.startswith("  lf:")
        or line.startswith("  rf:")
        or line.startswith("  lh:")
        or line.startswith("  rh:")
    ]
    return tuple((line, "") for line in lines)


def _same_robot(robot, reference, root_limits: bool = True) -> None:
    model, expected = robot.model.copy(), reference.model
    if not root_limits:  # example-robot-data bounds the free flyer's q to +-1, pinocchio does not
        model.lowerPositionLimit[:7] = expected.lowerPositionLimit[:7]
        model.upperPositionLimit[:7] = expected.upperPositionLimit[:7]
    assert model == expected
    assert robot.joint_names == reference.joint_names
    assert robot.foot_frame_ids == reference.foot_frame_ids
    assert robot.leg_joint_ids == reference.leg_joint_ids
    for field in ("q_standing", "lower_limit", "upper_limit", "effort_limit", "velocity_limit"):
        np.testing.assert_array_equal(
            getattr(robot, field), getattr(reference, field), err_msg=field
        )


def test_solo12_file(solo12_robot) -> None:
    spec = solo12_robot.spec
    assert isinstance(spec, robot_spec.UrdfRobotSpec) and solo12_robot.dh_spec is None
    assert spec.source.example_robot_data == "solo12" and spec.file == "solo12.yaml"
    assert solo12_robot.name == "solo12" and solo12_robot.foot_radius == 0.0
    assert solo12_robot.joint_names == tuple(
        f"{prefix}_{kind}" for prefix in ("FL", "FR", "HL", "HR") for kind in ("HAA", "HFE", "KFE")
    )
    model, joints = solo12_robot.model, solo12_robot.joint_q_indices()
    np.testing.assert_array_equal(joints, np.arange(7, 19))
    # The file's limits (front / hind triples) are the model's, written over the URDF's
    # placeholders.
    np.testing.assert_array_equal(
        solo12_robot.lower_limit, [-0.9, -1.8, -2.8] * 2 + [-0.9, -1.8, 0.05] * 2
    )
    np.testing.assert_array_equal(
        solo12_robot.upper_limit, [0.9, 1.8, -0.05] * 2 + [0.9, 1.8, 2.8] * 2
    )
    np.testing.assert_array_equal(model.lowerPositionLimit[joints], solo12_robot.lower_limit)
    np.testing.assert_array_equal(model.upperPositionLimit[joints], solo12_robot.upper_limit)
    np.testing.assert_array_equal(model.effortLimit[joints - 1], np.full(12, 2.7))
    np.testing.assert_array_equal(model.velocityLimit[joints - 1], np.full(12, 30.0))
    # The SRDF's standing joints, put on the ground.
    reference = np.array(model.referenceConfigurations["standing"])
    np.testing.assert_array_equal(solo12_robot.q_standing[7:], reference[7:])
    _, feet, _ = _standing_points(solo12_robot)
    assert min(feet[:, 2]) == pytest.approx(0.0, abs=1e-12)


def test_solo12_legs_found_from_the_urdf_names(tmp_path: Path, solo12_robot) -> None:
    path = _solo_copy(tmp_path, *_without_legs())
    assert "legs:" not in path.read_text() and "leg_prefixes" not in path.read_text()
    _same_robot(load_robot(str(path)), solo12_robot)


def test_solo12_from_urdf_files_by_relative_path(tmp_path: Path, solo12_robot) -> None:
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS["solo12"]()
    urdf, srdf = Path(loader.df_path).resolve(), Path(loader.srdf_path).resolve()
    folder = tmp_path / "robots"
    folder.mkdir()
    relative = {
        key: os.path.relpath(value, folder)
        for key, value in (("urdf", urdf), ("srdf", srdf), ("root", urdf.parents[3]))
    }
    path = _solo_copy(
        folder,
        (
            "example_robot_data: solo12",
            f"urdf: {relative['urdf']}\n  srdf: "
            f"{relative['srdf']}\n  package_root: {relative['root']}",
        ),
    )
    robot = load_robot(str(path))
    assert robot.spec.source.urdf == urdf and robot.spec.source.package_root == urdf.parents[3]
    _same_robot(robot, solo12_robot, root_limits=False)


URDF_BAD_FILES = [
    pytest.param(
        [("knee: FL_KFE", "knee: FL_KNE")],
        r"legs\.lf\.knee: no joint 'FL_KNE' in the URDF "
        r"\(joints: FL_HAA, FL_HFE, FL_KFE, FR_HAA, .*HR_KFE\)$",
        id="misnamed-joint",
    ),
    pytest.param(
        [("knee: FL_KFE", "knee: FR_KFE")],
        r"legs\.lf\.knee: joint 'FR_KFE' is not the knee joint of the foot 'FL_FOOT' \(its joints "
        r"from the base: FL_HAA, FL_HFE, FL_KFE\)",
        id="joint-of-another-leg",
    ),
    pytest.param(
        [("foot: HR_FOOT", "foot: HR_TOE")],
        r"legs\.rh\.foot: no frame 'HR_TOE' in the URDF "
        r"\(frames: .*HR_LOWER_LEG, HR_ANKLE, HR_FOOT\)$",
        id="misnamed-foot",
    ),
    pytest.param(
        [("effort_limit:", "effort_limits:")],
        r"effort_limits: unknown key; did you mean 'effort_limit'\?",
        id="unknown-key",
    ),
    pytest.param(
        [("hip_flexion: HL_HFE", "hip_flex: HL_HFE")],
        r"legs\.lh\.hip_flex: unknown key; did you mean 'hip_flexion'\?",
        id="unknown-leg-key",
    ),
    pytest.param(
        [("kind: urdf", "kind: urdff")],
        r"kind: expected one of .*did you mean 'urdf'\?",
        id="unknown-kind",
    ),
    pytest.param(
        [("foot_radius: 0.0", "foot_radius: true")],
        r"foot_radius: expected a number, got True \(bool\)",
        id="bool-radius",
    ),
    pytest.param(
        [("command: {length: 0.1,", "command: {length: 20,")],
        r"command\.length: must be within \[0, 10\] m, got 20$",
        id="command-too-long",
    ),
    pytest.param(
        [("command: {length: 0.1,", "command: {stride: 0.1,")],
        r"command\.stride: unknown key; \(known: length, height, speed\)$",
        id="command-unknown-key",
    ),
    pytest.param(
        [("effort_limit: [2.7, 2.7, 2.7]", "effort_limit: [2.7, yes, 2.7]")],
        r"effort_limit\[1\]: expected a number, got True \(bool\)",
        id="bool-limit",
    ),
    pytest.param(
        [("upper_limit: {front: [0.9,", "upper_limit: {front: [-0.95,")],
        r"lower_limit: must be below upper_limit, lf\.haa has -0\.9 >= -0\.95",
        id="limits-reversed",
    ),
    pytest.param(
        [("effort_limit: [2.7, 2.7, 2.7]", "effort_limit: {front: [2.7, 2.7, 2.7]}")],
        r"effort_limit\.hind: missing field",
        id="leg-values-half",
    ),
    pytest.param(
        [("reference: standing", "joints: [0.0, 0.8, 1.6]")],
        r"standing: lf\.kfe = 1\.6 is outside the joint limits \[-2\.8, -0\.05\]",
        id="standing-outside",
    ),
    pytest.param(
        [("reference: standing", "reference: sitting")],
        r"standing\.reference: no reference configuration 'sitting' in the SRDF \(has: standing, "
        r"straight_standing\)",
        id="unknown-reference",
    ),
    pytest.param(
        [("reference: standing", "reference: standing\n  joints: [0.0, 0.8, -1.6]")],
        r"standing: give exactly one of reference",
        id="two-standing-sources",
    ),
    pytest.param(
        [("example_robot_data: solo12", "example_robot_data: solo13")],
        r"model\.example_robot_data: no robot 'solo13' in example-robot-data \(robots: .*solo12",
        id="unknown-example-robot",
    ),
    pytest.param(
        [("example_robot_data: solo12", "example_robot_data: ur5")],
        r"model: expected a free-flyer root and 12 one-DOF joints",
        id="not-a-quadruped",
    ),
    pytest.param(
        [("example_robot_data: solo12", "urdf: urdf/missing.urdf")],
        r"model\.urdf: no file '.*/urdf/missing\.urdf'",
        id="missing-urdf",
    ),
    pytest.param(
        [("foot: FL_FOOT", "foot: FL_UPPER_LEG")],
        r"legs\.lf\.foot: frame 'FL_UPPER_LEG' hangs on 2 joints below the base "
        r"\(FL_HAA, FL_HFE\); a leg has 3$",
        id="leg-with-two-joints",
    ),
    pytest.param(
        [
            (
                "reference: standing",
                "joints: {front: [0.0, 0.8, -1.6], hind: [0.0, -1.2, 2.4]}",
            )
        ],
        r"standing: the pose does not reach the ground with every foot: with the lowest foot "
        r"on it, lh is 0\.107 m above it, rh is 0\.107 m above it$",
        id="standing-off-the-ground",
    ),
    pytest.param(
        [("name: solo12", "name: [solo")],
        r"not valid YAML at line \d+, column \d+",
        id="yaml-syntax",
    ),
]


@pytest.mark.parametrize(("replacements", "field"), URDF_BAD_FILES)
def test_bad_urdf_robot_file(tmp_path: Path, replacements, field: str) -> None:
    path = _solo_copy(tmp_path, *replacements)
    result = None
    with pytest.raises(RobotSpecError) as caught:
        result = load_robot(str(path))
    message = str(caught.value)
    assert result is None
    assert "\n" not in message, message
    assert re.match(r"solo12\.yaml: " + field, message), message


def test_urdf_leg_order_other_than_the_planners(tmp_path: Path) -> None:
    # ANYmal's URDF orders its legs LF, LH, RF, RH in q; the loader rebuilds the model with the
    # joints in the planner's order lf, rf, lh, rh (legs and feet found from the names).
    import example_robot_data

    path = tmp_path / "anymal.yaml"
    path.write_text(
        "kind: urdf\nname: anymal\nmodel: {example_robot_data: anymal}\n"
        "standing: {reference: standing}\n"
    )
    robot = load_robot(str(path))
    urdf = example_robot_data.load("anymal").model
    assert [urdf.names[j] for j in range(2, 5)] + [urdf.names[5]] == [
        "LF_HAA",
        "LF_HFE",
        "LF_KFE",
        "LH_HAA",
    ]
    assert robot.joint_names == tuple(
        f"{leg}_{kind}" for leg in ("LF", "RF", "LH", "RH") for kind in ("HAA", "HFE", "KFE")
    )
    assert tuple(robot.model.names[2:]) == robot.joint_names
    np.testing.assert_array_equal(robot.joint_q_indices(), np.arange(7, 19))
    np.testing.assert_array_equal(robot.joint_v_indices(), np.arange(6, 18))
    assert [robot.model.frames[f].name for f in robot.foot_frame_ids] == [
        "LF_FOOT",
        "RF_FOOT",
        "LH_FOOT",
        "RH_FOOT",
    ]
    # The SRDF's standing joints, in the new order: LF, RF from the URDF's q[7:10], q[13:16].
    reference = np.array(urdf.referenceConfigurations["standing"])
    np.testing.assert_array_equal(
        robot.q_standing[7:], reference[np.r_[7:10, 13:16, 10:13, 16:19]]
    )
    np.testing.assert_array_equal(
        np.array(robot.model.referenceConfigurations["standing"])[7:], robot.q_standing[7:]
    )
    assert robot.total_mass == pytest.approx(sum(i.mass for i in urdf.inertias), abs=1e-12)


def test_urdf_two_feet_on_one_leg(tmp_path: Path) -> None:
    path = _solo_copy(tmp_path, *_without_legs())
    path.write_text(path.read_text() + "legs:\n  rf: {foot: FL_ANKLE}\n")
    with pytest.raises(RobotSpecError) as caught:
        load_robot(str(path))
    message = str(caught.value)
    assert "\n" not in message
    assert re.match(
        r"solo12\.yaml: legs\.rf\.foot: frame 'FL_ANKLE' hangs on the joints of lf's foot "
        r"'FL_FOOT' \(FL_HAA, FL_HFE, FL_KFE\)$",
        message,
    ), message


def test_an_inertia_symmetric_within_the_tolerance_is_made_exactly_symmetric(tmp_path) -> None:
    """A file's inertia off symmetric by round-off (1e-13 kg m^2) loads, as the exactly symmetric
    matrix pinocchio asks for (it refuses the other)."""
    raw = _raw()
    raw["body"]["inertia"][0][1] = 1e-13
    path = tmp_path / "rounded.yaml"
    path.write_text(yaml.safe_dump(raw))
    robot = load_robot(str(path))
    inertia = robot.model.inertias[1].inertia
    np.testing.assert_array_equal(inertia, inertia.T)
    assert inertia[0, 1] == pytest.approx(0.5e-13, abs=1e-20)
