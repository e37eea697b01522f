"""Robot description files: the default robot's numbers, and bad input failing at load.

Bad files are made by loading config/default_robot.yaml, mutating a copy and parsing it (or
writing it to a temporary file).  The copy is a JSON round trip rather than copy.deepcopy:
the file's legs share their dh/links lists through a YAML anchor, and deepcopy would keep that
sharing, so a change meant for one leg would show up in all of them.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from quad_gait_planner.model import robot_file as robot_spec
from quad_gait_planner.model.robot_model import build_dh_robot, load_robot
from quad_gait_planner.model.robot_file import CONFIG_DIR, LEG_NAMES, RobotSpecError

DEFAULT_FILE = CONFIG_DIR / "default_robot.yaml"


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
    weighted = sum(model.inertias[j].mass * data.oMi[j].act(model.inertias[j].lever)
                   for j in range(1, model.njoints))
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
    assert default_robot.joint_names == tuple(f"{leg}_{kind}" for leg in LEG_NAMES
                                              for kind in ("haa", "hfe", "kfe"))
    raw = _raw()
    for index, leg in enumerate(LEG_NAMES):
        np.testing.assert_array_equal(default_robot.lower_limit[3 * index:3 * index + 3],
                                      raw["legs"][leg]["lower_limit"])
        np.testing.assert_array_equal(default_robot.upper_limit[3 * index:3 * index + 3],
                                      raw["legs"][leg]["upper_limit"])
        np.testing.assert_array_equal(default_robot.q_standing[default_robot.leg_q_indices(index)],
                                      raw["legs"][leg]["standing"])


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


BAD_INPUTS = [
    pytest.param(_negative_mass, r"legs\.lf\.links\[1\]\.mass", "positive", id="negative-mass"),
    pytest.param(_not_positive_definite, r"legs\.lh\.links\[2\]\.inertia", "positive definite",
                 id="inertia-not-pd"),
    pytest.param(_not_symmetric, r"^body\.inertia", "symmetric", id="inertia-not-symmetric"),
    pytest.param(_short_dh_row, r"legs\.rf\.dh\[0\]", "4 numbers", id="dh-row-length"),
    pytest.param(_missing_body_mass, r"^body\.mass", "missing", id="missing-body-mass"),
    pytest.param(_missing_leg, r"^robot\.legs", "['lf', 'lh', 'rf']", id="missing-leg"),
    pytest.param(_standing_outside_limits, r"legs\.lf\.standing", "limits", id="standing-outside"),
    pytest.param(_limits_inverted, r"legs\.lh\.lower_limit", "upper_limit", id="limits-inverted"),
    pytest.param(_nonfinite_mount, r"legs\.rh\.mount\.xyz", "finite", id="mount-nan"),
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
        with pytest.raises(RobotSpecError, match=field):
            result = loader(path) if loader is robot_spec.load_dh_robot else loader(str(path))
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
    with pytest.raises(RobotSpecError, match=r"^robot: expected a mapping"):
        robot_spec.parse_dh_robot([1, 2, 3])


@pytest.mark.parametrize("name", ["solo13", "does_not_exist", "config/missing_robot.yaml"])
def test_unknown_robot_name(name: str) -> None:
    with pytest.raises(RobotSpecError) as caught:
        load_robot(name)
    message = str(caught.value)
    assert message.startswith("robot:"), message
    assert repr(name) in message, message
