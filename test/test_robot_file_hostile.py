"""Hostile robot files: binary files, alias bombs, huge lists, deep nesting, duplicate keys,
hypothesis-generated mutations of config/robots/default.yaml, and URDF robot files that do not
fit their URDF (misnamed joints and feet, wrong leg prefixes, limits in the wrong order, a
standing pose off the ground, a URDF that is not a quadruped).  Each one either loads or fails
with one RobotSpecError line naming the file, quickly and in little memory -- never another
exception."""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quad_gait_planner.model import robot_file as robot_spec
from quad_gait_planner.model.robot_file import ROBOTS_DIR, RobotSpecError
from quad_gait_planner.model.robot_model import load_robot

DEFAULT_FILE = ROBOTS_DIR / "default.yaml"
DEFAULT_TEXT = DEFAULT_FILE.read_text()
RAW = json.loads(json.dumps(yaml.safe_load(DEFAULT_TEXT)))


def _refused(path: Path) -> str:
    """The one-line message of loading path, which must fail with RobotSpecError."""
    started = time.perf_counter()
    with pytest.raises(RobotSpecError) as caught:
        load_robot(str(path))
    assert time.perf_counter() - started < 5.0
    message = str(caught.value)
    assert "\n" not in message and path.name in message, message
    return message


def _write(tmp_path: Path, text: str, name: str = "hostile.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_the_default_file_with_its_anchors_still_loads() -> None:
    assert "&leg" in DEFAULT_TEXT and "*front_lower" in DEFAULT_TEXT
    assert robot_spec.load_robot_file(DEFAULT_FILE).name == "default"


def test_a_binary_file_is_not_utf8_text(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    assert _refused(path) == "robot file robot.yaml: not a UTF-8 text file"


def test_an_alias_bomb_is_refused(tmp_path: Path) -> None:
    """The billion laughs: 3.5 kB expanding to 9^9 strings (2.9 GB) are refused in milliseconds,
    by the alias count or (fewer aliases, still too many values) by the expanded size."""
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for level in range(1, 9):
        name, previous = chr(97 + level), chr(96 + level)
        lines.append(f"{name}: &{name} [{', '.join(['*' + previous] * 9)}]")
    assert "more than 64 aliases" in _refused(_write(tmp_path, "\n".join(lines)))
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for level in range(1, 6):
        name, previous = chr(97 + level), chr(96 + level)
        lines.append(f"{name}: &{name} [{', '.join(['*' + previous] * 10)}]")
    message = _refused(_write(tmp_path, "\n".join(lines), "bomb.yaml"))
    assert "expands to more than 20000 values" in message, message


def test_a_recursive_alias_is_refused(tmp_path: Path) -> None:
    assert "recursive alias" in _refused(_write(tmp_path, "a: &a [1, *a]\n"))


def test_a_file_over_one_megabyte_is_refused_unread(tmp_path: Path) -> None:
    """A 2-million-element list (1.6 GB as Python objects) never reaches the parser."""
    path = _write(tmp_path, "templates: [" + "0," * 2_000_000 + "0]\n")
    assert "larger than 1000 kB" in _refused(path)


def test_a_long_list_under_the_size_cap_is_refused_by_the_value_count(tmp_path: Path) -> None:
    path = _write(tmp_path, "templates: [" + "0," * 100_000 + "0]\n")
    assert "more than 20000 values" in _refused(path)


def test_deep_nesting_is_refused(tmp_path: Path) -> None:
    assert "nested deeper than 32 levels" in _refused(_write(tmp_path, "a: " + "[" * 200_000))


@pytest.mark.parametrize(
    "replace, key",
    [
        ("  mass: 24.0\n", "mass"),
        ("name: default\n", "name"),
        ("  lf:\n", "lf"),
    ],
)
def test_a_duplicate_key_is_refused_naming_it(tmp_path: Path, replace: str, key: str) -> None:
    assert replace in DEFAULT_TEXT
    if key == "lf":  # a whole leg twice: the second lf block replaces the rf label
        text = DEFAULT_TEXT.replace("  rf:\n", "  lf:\n")
    else:
        text = DEFAULT_TEXT.replace(replace, replace + replace, 1)
    assert f"duplicate key {key!r}" in _refused(_write(tmp_path, text))


def test_mass_true_is_refused(tmp_path: Path) -> None:
    text = DEFAULT_TEXT.replace("  mass: 24.0\n", "  mass: true\n")
    assert "body.mass: expected a number, got True (bool)" in _refused(_write(tmp_path, text))


@pytest.mark.parametrize(
    "value, reason",
    [
        ("0.3", "min_foot_load: must be within [0, 0.25] (a share of the weight), got 0.3"),
        ("-0.1", "min_foot_load: must be within [0, 0.25] (a share of the weight), got -0.1"),
        ("yes", "min_foot_load: expected a number, got True (bool)"),
    ],
)
def test_a_min_foot_load_outside_a_quarter_of_the_weight_is_refused(
    tmp_path: Path, value: str, reason: str
) -> None:
    assert "\nmin_foot_load: 0.07\n" in DEFAULT_TEXT
    text = DEFAULT_TEXT.replace("\nmin_foot_load: 0.07\n", f"\nmin_foot_load: {value}\n")
    assert reason in _refused(_write(tmp_path, text))


def test_a_misspelt_key_gets_a_guess(tmp_path: Path) -> None:
    text = DEFAULT_TEXT.replace("foot_radius:", "foot_radus:")
    assert "did you mean 'foot_radius'?" in _refused(_write(tmp_path, text))


def test_a_directory_and_a_missing_file_are_one_line(tmp_path: Path) -> None:
    for path in (tmp_path, tmp_path / "missing.yaml"):
        with pytest.raises(RobotSpecError) as caught:
            robot_spec.load_robot_file(path)
        assert "\n" not in str(caught.value) and "cannot read" in str(caught.value)


# --- hypothesis: mutations of the default robot file -----------------------------------------

ODD_VALUES = st.one_of(
    st.sampled_from(
        [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-300, 0, -1, -0.5, 10**400, True]
    ),
    st.sampled_from([None, "", "text", [], {}, [0.0], {"a": 1}, [[1, 2], [3]]]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
)


def _paths(value, prefix=()) -> list[tuple]:
    """Every path (keys and indices) into value, value itself excluded."""
    found = []
    if isinstance(value, (dict, list)):
        for key, child in value.items() if isinstance(value, dict) else enumerate(value):
            found.append(prefix + (key,))
            found.extend(_paths(child, prefix + (key,)))
    return found


def _parent(raw, path: tuple):
    for key in path[:-1]:
        raw = raw[key]
    return raw


def is_scalable(value) -> bool:
    """A number whose product with the scale factors stays a float (huge ints overflow)."""
    return isinstance(value, (int, float)) and abs(value) < 1e9


@st.composite
def mutated_files(draw) -> dict:
    raw = json.loads(json.dumps(RAW))
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        paths = _paths(raw)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(raw, path), path[-1]
        action = draw(st.sampled_from(["delete", "rename", "replace", "scale"]))
        if action == "delete":
            del parent[key]
        elif action == "rename" and isinstance(parent, dict):
            new = draw(st.sampled_from([key + "s", key[:-1], key.upper(), "x" + key, "legs"]))
            parent[new] = parent.pop(key)
        elif action == "scale" and is_scalable(parent[key]):
            parent[key] = parent[key] * draw(st.sampled_from([-1.0, 0.0, 1e-9, 1e9, 1e300]))
        else:
            parent[key] = copy.deepcopy(draw(ODD_VALUES))  # sampled values are shared
    return raw


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(raw=mutated_files())
def test_a_mutated_default_file_loads_or_fails_in_one_line(tmp_path: Path, raw: dict) -> None:
    path = tmp_path / "mutant.yaml"
    path.write_text(yaml.safe_dump(raw, allow_unicode=True))
    try:
        robot = load_robot(str(path))
    except RobotSpecError as error:
        message = str(error)
        assert "\n" not in message and message.startswith("mutant.yaml: "), message
    else:
        assert robot.model.nq == 19 and math.isfinite(robot.total_mass)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_damaged_bytes_load_or_fail_in_one_line(tmp_path: Path, data) -> None:
    content = bytearray(DEFAULT_TEXT.encode())
    for _ in range(data.draw(st.integers(min_value=1, max_value=8))):
        index = data.draw(st.integers(min_value=0, max_value=len(content) - 1))
        content[index] = data.draw(st.integers(min_value=0, max_value=255))
    path = tmp_path / "damaged.yaml"
    path.write_bytes(bytes(content))
    try:
        load_robot(str(path))
    except RobotSpecError as error:
        assert "\n" not in str(error) and "damaged.yaml" in str(error), str(error)


# --- URDF robot files that do not fit their URDF ----------------------------------------------


def _robot_copy(tmp_path: Path, name: str, *replacements: tuple[str, str]) -> Path:
    """config/robots/<name>.yaml in tmp_path as bad.yaml, each (old, new) replaced once."""
    text = (ROBOTS_DIR / f"{name}.yaml").read_text()
    for old, new in replacements:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return _write(tmp_path, text, "bad.yaml")


def _without_leg_names(text: str) -> str:
    return "".join(
        line
        for line in text.splitlines(keepends=True)
        if not line.startswith("legs:") and "{hip_abduction:" not in line
    )


def test_a_misnamed_unitree_joint_lists_the_urdfs_joints(tmp_path: Path) -> None:
    path = _robot_copy(tmp_path, "go2", ("knee: FL_calf_joint", "knee: FL_knee_joint"))
    assert _refused(path) == (
        "bad.yaml: legs.lf.knee: no joint 'FL_knee_joint' in the URDF (joints: FL_hip_joint, "
        "FL_thigh_joint, FL_calf_joint, FR_hip_joint, FR_thigh_joint, FR_calf_joint, "
        "RL_hip_joint, RL_thigh_joint, RL_calf_joint, RR_hip_joint, RR_thigh_joint, "
        "RR_calf_joint)"
    )


def test_a_misnamed_foot_lists_the_frames_shortened(tmp_path: Path) -> None:
    path = _robot_copy(tmp_path, "anymal_c", ("foot: RH_FOOT", "foot: RH_TOE"))
    message = _refused(path)
    assert message.startswith(
        "bad.yaml: legs.rh.foot: no frame 'RH_TOE' in the URDF (frames: root_joint, base, "
    ), message
    assert message.endswith(", ... (144 in all))"), message
    assert message.count(", ") == 40, message


def test_leg_prefixes_the_urdf_does_not_have(tmp_path: Path) -> None:
    text = _without_leg_names((ROBOTS_DIR / "hyq.yaml").read_text())
    text += "leg_prefixes: {lf: LF, rf: RF, lh: HL, rh: HR}\n"
    message = _refused(_write(tmp_path, text, "bad.yaml"))
    assert message.startswith(
        "bad.yaml: leg_prefixes.lh: no frame 'HL_FOOT' (any case) in the URDF; give "
        "legs.lh.foot (frames: root_joint, base_link, "
    ), message


def test_the_legs_found_from_the_names_of_every_urdf(tmp_path: Path) -> None:
    """Without legs: the loader finds the same joints and feet as the shipped files name."""
    for name in ("go2", "anymal_c", "hyq"):
        text = _without_leg_names((ROBOTS_DIR / f"{name}.yaml").read_text())
        assert "legs:" not in text
        robot = load_robot(str(_write(tmp_path, text, f"{name}_found.yaml")))
        shipped = load_robot(name)
        assert robot.joint_names == shipped.joint_names
        assert robot.foot_frame_ids == shipped.foot_frame_ids
        np.testing.assert_array_equal(robot.q_standing, shipped.q_standing)


def test_limits_in_the_wrong_order(tmp_path: Path) -> None:
    path = _robot_copy(tmp_path, "anymal", ("  rh: [-0.49, -1.6, 0.05]", "  rh: [0.72, 1.6, 2.6]"))
    assert _refused(path) == (
        "bad.yaml: lower_limit: must be below upper_limit, rh.haa has 0.72 >= 0.72"
    )


def test_a_standing_pose_that_does_not_reach_the_ground(tmp_path: Path) -> None:
    path = _robot_copy(
        tmp_path,
        "laikago",
        (
            "joints: [0.0, 0.67, -1.3]",
            "joints: {front: [0.0, 0.67, -1.3], hind: [0.0, 0.9, -2.2]}",
        ),
    )
    message = _refused(path)
    assert message.startswith(
        "bad.yaml: standing: the pose does not reach the ground with every foot: with the "
        "lowest foot on it, lh is 0."
    ), message
    assert "rh is 0." in message and "lf is" not in message, message


def test_a_urdf_that_is_not_a_quadruped(tmp_path: Path) -> None:
    """A URDF of two 3-joint legs: 6 joints, not 12."""
    links = ['<link name="base"/>']
    joints = []
    for leg in ("left", "right"):
        parent = "base"
        for kind, axis in (("haa", "1 0 0"), ("hfe", "0 1 0"), ("kfe", "0 1 0")):
            child = f"{leg}_{kind}_link"
            links.append(
                f'<link name="{child}"><inertial><mass value="0.5"/>'
                '<inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/>'
                "</inertial></link>"
            )
            joints.append(
                f'<joint name="{leg}_{kind}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{child}"/><origin xyz="0 0 -0.1"/><axis xyz="{axis}"/>'
                '<limit lower="-1" upper="1" effort="10" velocity="10"/></joint>'
            )
            parent = child
    (tmp_path / "biped.urdf").write_text(
        f'<robot name="biped">{"".join(links)}{"".join(joints)}</robot>'
    )
    path = _write(
        tmp_path,
        "kind: urdf\nname: biped\nmodel: {urdf: biped.urdf}\nstanding: {joints: [0, 0, 0]}\n",
        "bad.yaml",
    )
    assert _refused(path) == (
        "bad.yaml: model: expected a free-flyer root and 12 one-DOF joints (nq 19, nv 18), got "
        "nq 13, nv 12 (joints: root_joint, left_haa, left_hfe, left_kfe, right_haa, right_hfe, "
        "right_kfe)"
    )
