"""The README's commands and code, exercised: every fenced block is run verbatim, or checked
the way it can be here (a ROS install's commands against what they resolve), and a command no
handler knows fails the test.  The demo's printed table must be the README's."""

from __future__ import annotations

import ast
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from ament_index_python.packages import get_package_prefix, get_package_share_directory

REPO_ROOT = Path(__file__).resolve().parents[1]
README = (REPO_ROOT / "README.md").read_text()
TIMEOUT = 600.0  # [s] a first run on a machine compiles a robot's C code

pytestmark = pytest.mark.slow


def fenced_blocks(text: str) -> list[tuple[str, str]]:
    """(language, body) of every fenced block."""
    return [
        (found.group(1), found.group(2))
        for found in re.finditer(r"^```(\w*)\n(.*?)^```$", text, re.M | re.S)
    ]


def commands(text: str) -> list[str]:
    """Every command line of the bash blocks (comments stripped)."""
    lines = []
    for language, body in fenced_blocks(text):
        if language == "bash":
            lines += [line.split("  #")[0].strip() for line in body.splitlines() if line.strip()]
    return lines


def run(
    command: str | list[str], cwd: Path, timeout: float = TIMEOUT
) -> subprocess.CompletedProcess:
    """A command in the project environment, from ``cwd``."""
    argv = shlex.split(command) if isinstance(command, str) else command
    if argv[0] == "scripts/with_env.sh":
        argv = argv[1:]
    completed = subprocess.run(
        [str(REPO_ROOT / "scripts" / "with_env.sh"), *argv],
        cwd=cwd,
        text=True,
        capture_output=True,
        timeout=timeout,
    )
    assert (
        completed.returncode == 0
    ), f"{command}\n{completed.stdout[-3000:]}\n{completed.stderr[-3000:]}"
    return completed


def requirement_pins() -> dict[str, str]:
    """name -> the version requirements.txt gives it."""
    pins = {}
    for line in (REPO_ROOT / "requirements.txt").read_text().splitlines():
        found = re.match(r"^([A-Za-z0-9_.\-]+)\s*([=<>].*)$", line.split("#")[0].strip())
        if found:
            pins[found.group(1)] = found.group(2)
    return pins


def check_make_target(command: str, tmp_path: Path) -> None:
    target = command.split()[1]
    subprocess.run(["make", "-n", target], cwd=REPO_ROOT, check=True, capture_output=True)


def check_pip_pins(command: str, tmp_path: Path) -> None:
    pins = requirement_pins()
    for word in shlex.split(command)[2:]:
        name, version = re.match(r"^([A-Za-z0-9_.\-]+)(.*)$", word).groups()
        assert (
            pins.get(name) == version
        ), f"README installs {word}, requirements.txt has {name}{pins.get(name)}"


def check_ros2_run(command: str, tmp_path: Path) -> None:
    package, executable = command.split()[2:4]
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    assert path.is_file(), f"{command}: ros2 run resolves {path}, which is missing"


def check_ros2_launch(command: str, tmp_path: Path) -> None:
    """The launch file is installed and declares every argument the command gives."""
    package, launch_file, *arguments = command.split()[2:]
    path = Path(get_package_share_directory(package)) / "launch" / launch_file
    assert path.is_file(), f"{command}: {path} is missing"
    declared = {
        call.args[0].value
        for call in ast.walk(ast.parse(path.read_text()))
        if isinstance(call, ast.Call)
        and getattr(call.func, "id", None) == "DeclareLaunchArgument"
    }
    for argument in arguments:
        assert argument.split(":=")[0] in declared, f"{command}: {argument} is not declared"


def check_colcon_build(command: str, tmp_path: Path) -> None:
    paths = command.split("--paths")[1].split()
    for path in paths:
        relative = Path(path).relative_to("src/quad_gait_planner")
        assert (REPO_ROOT / relative / "package.xml").is_file(), path


def check_workspace_setup(command: str, tmp_path: Path) -> None:
    """The ROS install's workspace commands (mkdir, clone, sourcing): nothing to resolve here but
    that they name this repository and the standard Jazzy prefix."""
    assert (
        "quad_gait_planner" in command
        or "/opt/ros/jazzy" in command
        or command == "source install/setup.bash"
    )


def run_verbatim(command: str, tmp_path: Path) -> None:
    completed = run(command, tmp_path)
    if "quad-gait plan" in command:
        assert "cycle 3: per = " in completed.stdout
        assert (tmp_path / "out" / "plan.json").stat().st_size > 10_000
        assert (tmp_path / "out" / "plan.png").read_bytes()[:4] == b"\x89PNG"
    if "quad-gait analyze" in command:
        assert (tmp_path / "out" / "analysis").is_dir() and any(
            (tmp_path / "out" / "analysis").iterdir()
        )


HANDLERS = [
    (r"^make (demo|test|test-fast|lint)$", check_make_target),
    (r"^pip install ", check_pip_pins),
    (r"^ros2 run quad_gait_planner \w+$", check_ros2_run),
    (r"^ros2 launch quad_gait_planner \S+\.launch\.py( \w+:=\S+)*$", check_ros2_launch),
    (r"^colcon build --paths ", check_colcon_build),
    (
        r"^(mkdir -p ~/ws/src && cd ~/ws/src && git clone|cd ~/ws && source"
        r"|source install/setup.bash)",
        check_workspace_setup,
    ),
    (r"^scripts/with_env.sh quad-gait (plan|analyze) ", run_verbatim),
]


@pytest.mark.parametrize("command", commands(README))
def test_every_readme_command_is_exercised(command, tmp_path):
    handlers = [handler for pattern, handler in HANDLERS if re.search(pattern, command)]
    assert handlers, f"the README's command {command!r} is exercised by no test: add a handler"
    handlers[0](command, tmp_path)


def test_readme_python_runs_verbatim(tmp_path):
    blocks = [body for language, body in fenced_blocks(README) if language == "python"]
    assert blocks
    for body in blocks:
        completed = subprocess.run(
            [str(REPO_ROOT / "scripts" / "with_env.sh"), sys.executable, "-c", body],
            cwd=tmp_path,
            text=True,
            capture_output=True,
            timeout=TIMEOUT,
        )
        assert completed.returncode == 0, completed.stderr[-3000:]
        assert completed.stdout.startswith("True "), completed.stdout


@pytest.mark.parametrize(
    "example", sorted((REPO_ROOT / "examples").glob("*.py")), ids=lambda path: path.name
)
def test_examples_run(example, tmp_path):
    completed = run([sys.executable, str(example)], tmp_path)
    assert completed.stdout.strip(), f"{example.name} printed nothing"


MEASURED_MARGIN = 10
"""The demo row's measured-margin word:
# length height speed | ok per yh plan mm measured mm ..."""


def table_rows(text: str) -> list[list[str]]:
    """The demo table's rows (those starting with the command's number), as words."""
    return [
        line.split() for line in text.splitlines() if re.match(r"^\s*\d+\s+\d+\.\d{3}\s", line)
    ]


def test_demo_prints_the_readme_table(tmp_path):
    expected = next(
        table_rows(body)
        for language, body in fenced_blocks(README)
        if language == "" and table_rows(body)
    )
    completed = run(["demo", "--out", str(tmp_path / "demo")], tmp_path)
    printed = table_rows(completed.stdout)
    assert len(printed) == len(expected), completed.stdout
    for got, want in zip(printed, expected):
        assert len(got) == len(want) == 16, (got, want)
        # the measured margin (column 10): the plant's last digit may round either way
        assert float(got[MEASURED_MARGIN]) == pytest.approx(
            float(want[MEASURED_MARGIN]), abs=0.11
        ), (got, want)
        assert (
            got[:MEASURED_MARGIN] + got[MEASURED_MARGIN + 1 :]
            == want[:MEASURED_MARGIN] + want[MEASURED_MARGIN + 1 :]
        )
    assert (tmp_path / "demo" / "default" / "demo.mcap").stat().st_size > 0
