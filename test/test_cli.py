"""``quad-gait plan`` as a user runs it: a subprocess writing the documented JSON and a plot, and
failing loudly (non-zero exit, reason printed) for infeasible and bad commands.

All the runs are started at once in a module fixture (each one loads a robot and builds an NLP,
a few seconds of CPU) and collected as the tests need them.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hostile_inputs import GOOD, bad_invocations
from quad_gait_planner.model.robot_file import LEG_NAMES
from quad_gait_planner.gait.support_polygon import SupportPolygon

TIMEOUT = 300.0  # [s], the first run on a machine compiles the C code of the model
TABLE2 = {"step_duration", "per", "xh", "xh1", "xdh1", "xdd1", "yh1", "yh2", "yh3", "xal", "zal"}


def _command_line() -> list[str]:
    """The installed console script if it is on PATH (scripts/with_env.sh puts it there), else
    the module."""
    script = shutil.which("quad-gait")
    return [script] if script else [sys.executable, "-m", "quad_gait_planner.cli"]


RUNS = {
    "default": ["--length", "0.2", "--height", "0.05", "--speed", "0.05"],
    "three_cycles": ["--length", "0.2", "--height", "0.05", "--speed", "0.05", "--cycles", "3"],
    "solo12": ["--robot", "solo12", "--length", "0.12", "--height", "0.04", "--speed", "0.03"],
    "infeasible": ["--length", "0.2", "--height", "0.05", "--speed", "0.2"],
    "bad_length": ["--length", "-1", "--height", "0.05", "--speed", "0.05"],
    "bad_speed": ["--length", "0.2", "--height", "0.05", "--speed", "0.0001"],
    "not_a_number": ["--length", "0.2", "--height", "high", "--speed", "0.05"],
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path, Path]]:
    directory = tmp_path_factory.mktemp("cli")
    started = {}
    for name, arguments in RUNS.items():
        json_path, plot_path = directory / f"{name}.json", directory / f"{name}.png"
        command = [
            *_command_line(),
            "plan",
            *arguments,
            "--json",
            str(json_path),
            "--plot",
            str(plot_path),
        ]
        started[name] = (
            subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True),
            command,
            json_path,
            plot_path,
        )
    finished = {}
    for name, (process, command, json_path, plot_path) in started.items():
        try:
            stdout, stderr = process.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            process.kill()
            stdout, stderr = process.communicate()
        finished[name] = (
            subprocess.CompletedProcess(command, process.returncode, stdout, stderr),
            json_path,
            plot_path,
        )
    return finished


def _strict_json(path: Path) -> dict:
    """The document, refusing NaN and Infinity (not JSON)."""

    def refuse(constant):
        raise ValueError(f"{path.name}: {constant} is not valid JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def _check_walk_document(document: dict, robot_joint_prefix: str, cycles: int = 1) -> None:
    assert document["success"] is True and document["reason"] == "ok"
    assert document["leg_names"] == list(LEG_NAMES) == ["lf", "rf", "lh", "rh"]
    names = document["joint_names"]
    assert len(names) == 12 and names[0].startswith(robot_joint_prefix)
    assert len(document["cycles"]) == cycles
    start = 0.0
    for cycle in document["cycles"]:
        assert cycle["start_time"] == pytest.approx(start, abs=1e-9)
        _check_cycle(cycle, document["command"])
        start = cycle["samples"]["time"][-1]


def _check_cycle(document: dict, command: dict) -> None:
    assert document["success"] is True and document["reason"] == "ok"
    samples = document["samples"]
    time = np.array(samples["time"]) - document["start_time"]
    count = len(time)
    T = document["parameters"]["step_duration"]
    assert count == int(round(4 * T * 100)) + 1 and time[0] == 0.0
    np.testing.assert_allclose(np.diff(time), 0.01, atol=1e-9)
    base = np.array(samples["base_position"])
    quaternion = np.array(samples["base_quaternion"])
    assert base.shape == (count, 3) and quaternion.shape == (count, 4)
    np.testing.assert_allclose(np.linalg.norm(quaternion, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(
        quaternion, np.tile([0.0, 0.0, 0.0, 1.0], (count, 1))
    )  # x y z w, level
    for field in ("joint_positions", "joint_velocities", "joint_accelerations"):
        assert np.array(samples[field]).shape == (count, 12), field
    stance = np.array(samples["stance"])
    assert stance.shape == (count, 4) and stance.dtype == bool
    assert set(stance.sum(axis=1)) == {3, 4}
    feet = np.array(samples["foot_positions"])
    assert feet.shape == (count, 4, 3)
    zmp, margin = np.array(samples["zmp"]), np.array(samples["margin"])
    assert zmp.shape == (count, 2) and margin.shape == (count,)
    polygons = samples["support_polygon"]
    assert len(polygons) == count
    for k in range(0, count, 7):
        polygon = SupportPolygon(np.array(polygons[k]))
        assert len(polygons[k]) == stance[k].sum()
        hull = SupportPolygon.from_points(feet[k][stance[k]][:, :2])
        np.testing.assert_allclose(polygon.vertices, hull.vertices, atol=1e-12)
        assert polygon.signed_distance(zmp[k]) == pytest.approx(margin[k], abs=1e-9)
    assert margin.min() == pytest.approx(document["recheck_margin"], abs=2e-3)
    assert document["min_margin"] >= 0.0 and margin.min() > 0.0
    parameters = document["parameters"]
    assert 0.1 <= parameters["per"] <= 0.9 and parameters["yh"] >= 0.0
    table = parameters["table2_first_step"]
    assert set(table) == TABLE2
    assert table["xh"] == pytest.approx(command["length"] / 4)
    assert table["xh1"] == pytest.approx(parameters["per"] * command["length"] / 4)
    assert table["xal"] == pytest.approx(command["length"]) and table["zal"] == pytest.approx(
        command["height"]
    )
    assert T == pytest.approx(command["length"] / (4 * command["speed"]))
    solver = document["solver"]
    assert solver["status"] == "Solve_Succeeded"
    assert isinstance(solver["iterations"], int) and solver["iterations"] >= 0
    assert solver["solve_time"] >= 0.0
    assert document["max_feasible_speed"] is None


def test_plan_writes_the_documented_json(runs) -> None:
    completed, json_path, _ = runs["default"]
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert "cycle 1: per = " in completed.stdout
    document = _strict_json(json_path)
    assert document["robot"] == "default" and document["sequence"] == "B"
    assert document["command"] == {
        "length": 0.2,
        "height": 0.05,
        "speed": 0.05,
        "lateral": 0.0,
        "turn": 0.0,
    }
    _check_walk_document(document, "lf_")
    assert document["cycles"][0]["solver"]["iterations"] > 0, "planned from standing: solved"
    assert document["joint_names"] == [
        f"{leg}_{joint}" for leg in LEG_NAMES for joint in ("haa", "hfe", "kfe")
    ]


def test_plan_writes_every_cycle_joined_end_to_start(runs) -> None:
    completed, json_path, _ = runs["three_cycles"]
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert "cycle 3: per = " in completed.stdout
    document = _strict_json(json_path)
    _check_walk_document(document, "lf_", cycles=3)
    later = [cycle["solver"]["iterations"] for cycle in document["cycles"][1:]]
    assert later == [
        0,
        0,
    ], "a repeated command from its own end state is the previous plan moved on"
    for before, after in zip(document["cycles"], document["cycles"][1:]):
        for field in (
            "time",
            "base_position",
            "joint_positions",
            "joint_velocities",
            "foot_positions",
        ):
            np.testing.assert_allclose(
                after["samples"][field][0], before["samples"][field][-1], atol=1e-9, err_msg=field
            )
    first, last = document["cycles"][0]["samples"], document["cycles"][-1]["samples"]
    assert last["base_position"][-1][0] - first["base_position"][0][0] == pytest.approx(
        0.6, abs=1e-6
    )


def test_plan_writes_a_plot(runs) -> None:
    completed, _, plot_path = runs["default"]
    assert completed.returncode == 0
    assert plot_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plot_path.stat().st_size > 10_000


def test_solo12_uses_its_urdf_joint_names(runs) -> None:
    completed, json_path, plot_path = runs["solo12"]
    assert completed.returncode == 0, completed.stdout + completed.stderr
    document = _strict_json(json_path)
    assert document["joint_names"] == [
        f"{leg}_{joint}" for leg in ("FL", "FR", "HL", "HR") for joint in ("HAA", "HFE", "KFE")
    ]
    _check_walk_document(document, "FL_")
    assert plot_path.stat().st_size > 10_000


def test_infeasible_command_exits_non_zero_with_the_reason(runs) -> None:
    completed, json_path, plot_path = runs["infeasible"]
    assert completed.returncode != 0
    assert "infeasible" in completed.stdout and "zmp" in completed.stdout
    assert "largest feasible speed" in completed.stdout
    document = _strict_json(json_path)
    assert document["success"] is False and "zmp" in document["reason"]
    speed = document["cycles"][0]["max_feasible_speed"]
    assert isinstance(speed, float) and 0.0 < speed < 0.2 and math.isfinite(speed)
    assert not plot_path.exists()


@pytest.mark.parametrize("run, field", [("bad_length", "length"), ("bad_speed", "speed")])
def test_bad_command_exits_non_zero_naming_the_field(runs, run, field) -> None:
    completed, json_path, _ = runs[run]
    assert completed.returncode != 0
    assert f"rejected: {field}:" in completed.stdout, completed.stdout
    document = _strict_json(json_path)
    assert document["success"] is False and document["reason"].startswith(f"{field}:")
    assert document["cycles"][0]["solver"]["iterations"] == 0


def test_argument_that_is_not_a_number_is_refused(runs) -> None:
    completed, json_path, _ = runs["not_a_number"]
    assert completed.returncode == 2
    assert "--height" in completed.stderr and "invalid float value" in completed.stderr
    assert not json_path.exists()


# --- bad invocations: one line on stderr, exit status 2, before any solve ----------------------


def test_each_bad_invocation_is_one_line_and_exit_2(tmp_path, capsys) -> None:
    from quad_gait_planner.cli import main

    for argv, expected in bad_invocations(tmp_path):
        status = main(argv)
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert status == 2, (argv, captured.err)
        assert len(lines) == 1 and expected in lines[0], (argv, captured.err)
        prog = "quad-gait analyze" if argv[0] == "analyze" else "quad-gait plan"
        assert lines[0].startswith(f"{prog}: error: "), lines[0]
        assert "cycle 1" not in captured.out
    assert not list(tmp_path.glob("*.json"))


def test_a_write_that_fails_after_the_solve_is_one_line(tmp_path, capsys, monkeypatch) -> None:
    """A full device under --json: the write fails after the plan; one line, exit 1."""
    from quad_gait_planner import cli

    def write_json(plans, robot, path, min_foot_load):
        raise OSError(28, "No space left on device", str(path))

    class Plan:
        success, reason = False, "length: stub"

    class Planner:
        def __init__(self, config, robot):
            self.robot = robot

        def plan(self, *arguments, **keywords):
            return Plan()

    monkeypatch.setattr(cli, "Planner", Planner)
    monkeypatch.setattr(cli, "write_json", write_json)
    status = cli.main(GOOD + ["--json", str(tmp_path / "plan.json")])
    captured = capsys.readouterr()
    assert status == 1 and len(captured.err.strip().splitlines()) == 1, captured.err
    assert captured.err.strip().endswith("plan.json: No space left on device"), captured.err


# --- hypothesis: random argument lists never end in a traceback --------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

OPTIONS = ["--length", "--height", "--speed", "--robot", "--sequence", "--cycles", "--margin"]
OPTIONS += ["--json", "--plot", "--out", "--rate", "--no-plan", "-h"]
VALUES = ["0.2", "0.05", "nan", "inf", "-inf", "-1", "0", "1e400", "1e-300", "3", "1000", "1001"]
VALUES += ["abc", "", "B", "Z", "default", "solo12", "both", "/proc/x", "/etc/passwd/x", "/"]
VALUES += ["-3", "0.1", "10", "out.json", "\u00e9", "--", "=", "plan", "analyze"]
TOKENS = st.one_of(
    st.sampled_from(OPTIONS),
    st.sampled_from(VALUES),
    st.text(max_size=8),
    st.floats().map(repr),
    st.integers().map(str),
)
ARGUMENTS = st.tuples(
    st.sampled_from(["plan", "analyze", "nonsense"]), st.lists(TOKENS, max_size=12)
).map(lambda pair: [pair[0], *pair[1]])


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(argv=ARGUMENTS)
def test_random_arguments_never_raise_a_traceback(argv, tmp_path, monkeypatch, capsys) -> None:
    """main(argv) in-process with the solve and the analyses stubbed out (the robot files are
    loaded for real): it returns 0, 1 or 2, or argparse exits with 0 (help) or 2."""
    from quad_gait_planner import cli
    from quad_gait_planner.evaluation import analysis_cli

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli, "Planner", lambda config, robot: robot)
    monkeypatch.setattr(cli, "_run", lambda planner, args, min_foot_load: 0)
    monkeypatch.setattr(analysis_cli, "_analyze", lambda args: 0)
    try:
        status = cli.main(list(argv))
    except SystemExit as exit:
        assert exit.code in (0, 2), argv
    else:
        assert status in (0, 1, 2), argv
        if status:
            assert len(capsys.readouterr().err.strip().splitlines()) == 1, argv
    capsys.readouterr()
