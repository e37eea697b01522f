"""Packaging tests: custom messages, ament index / console scripts, ROS-free core.

Run inside the project environment (``scripts/with_env.sh pytest test``), i.e.
with ``install/setup.bash`` sourced after ``make build``.
"""

from __future__ import annotations

import ast
import os
import shutil
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = REPO_ROOT / "quad_gait_planner"
PACKAGE_NAME = "quad_gait_planner"
LEG_NAMES = ["lf", "rf", "lh", "rh"]


# --------------------------------------------------------------------------
# (a) custom messages
# --------------------------------------------------------------------------


def _step_command():
    from quad_gait_msgs.msg import StepCommand

    cmd = StepCommand()
    cmd.header.stamp.sec = 12
    cmd.header.stamp.nanosec = 345_000_000
    cmd.header.frame_id = "base_link"
    cmd.length = 0.15
    cmd.height = 0.05
    cmd.speed = 0.1
    return cmd


def _gait_plan():
    from quad_gait_msgs.msg import GaitPlan

    plan = GaitPlan()
    plan.header.frame_id = "odom"
    plan.header.stamp.sec = 13
    plan.command = _step_command()
    plan.success = True
    plan.reason = ""
    plan.sequence = "lf,rh,rf,lh"
    plan.per = 0.4
    plan.yh = 0.02
    plan.step_duration = 1.5
    plan.min_zmp_margin = 0.012
    plan.solve_time = 0.21
    plan.iterations = 17
    plan.solver_status = "Solve_Succeeded"
    n = 5
    plan.time = [0.1 * k for k in range(n)]
    plan.base_positions = [value for k in range(n) for value in (0.03 * k, 0.0, 0.235)]
    plan.base_orientations = [0.0, 0.0, 0.0, 1.0] * n
    plan.planned_zmp_x = [0.01 * k for k in range(n)]
    plan.planned_zmp_y = [-0.005 * k for k in range(n)]
    plan.contact_mask = [0b1111, 0b1110, 0b1111, 0b0111, 0b1111]
    plan.leg_names = list(LEG_NAMES)
    return plan


def test_step_command_fields():
    from quad_gait_msgs.msg import StepCommand

    assert StepCommand.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "length": "double",
        "height": "double",
        "speed": "double",
        "lateral": "double",
        "turn": "double",
    }


def test_gait_plan_fields():
    from quad_gait_msgs.msg import GaitPlan

    assert GaitPlan.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "command": "quad_gait_msgs/StepCommand",
        "execution_start": "builtin_interfaces/Time",
        "foot_positions": "sequence<double>",
        "success": "boolean",
        "reason": "string",
        "start_state": "string",
        "sequence": "string",
        "per": "double",
        "yh": "double",
        "step_duration": "double",
        "min_zmp_margin": "double",
        "min_load_share": "double",
        "solve_time": "double",
        "iterations": "int32",
        "solver_status": "string",
        "time": "sequence<double>",
        "base_positions": "sequence<double>",
        "base_orientations": "sequence<double>",
        "planned_zmp_x": "sequence<double>",
        "planned_zmp_y": "sequence<double>",
        "contact_forces": "sequence<double>",
        "contact_mask": "sequence<uint8>",
        "leg_names": "sequence<string>",
    }


@pytest.mark.parametrize("make_msg", [_step_command, _gait_plan], ids=["StepCommand", "GaitPlan"])
def test_message_serialisation_round_trip(make_msg):
    from rclpy.serialization import deserialize_message, serialize_message

    msg = make_msg()
    data = serialize_message(msg)
    assert isinstance(data, bytes) and len(data) > 0
    back = deserialize_message(data, type(msg))
    assert back == msg
    assert back is not msg


def test_gait_plan_contact_mask_bits():
    plan = _gait_plan()
    # bit i <-> leg_names[i]; 0b1110 means lf in swing, the others in stance.
    stance = [[bool(m >> i & 1) for i in range(len(plan.leg_names))] for m in plan.contact_mask]
    assert stance[1] == [False, True, True, True]
    assert stance[3] == [True, True, True, False]


# --------------------------------------------------------------------------
# (b) ament index and console scripts (what `ros2 run` resolves)
# --------------------------------------------------------------------------


def test_package_registered_in_ament_index():
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    prefix = Path(get_package_prefix(PACKAGE_NAME))
    assert prefix.is_dir()
    share = Path(get_package_share_directory(PACKAGE_NAME))
    assert (share / "package.xml").is_file()
    assert Path(get_package_prefix("quad_gait_msgs")).is_dir()


@pytest.mark.parametrize("exe", ["quad-gait", "planner", "plant", "viewer", "recorder", "demo"])
def test_console_script_where_ros2_run_looks(exe):
    from ament_index_python.packages import get_package_prefix

    path = Path(get_package_prefix(PACKAGE_NAME)) / "lib" / PACKAGE_NAME / exe
    assert (
        path.is_file()
    ), f"{path} missing (setup.cfg must install scripts to $base/lib/{PACKAGE_NAME})"
    assert os.access(path, os.X_OK), f"{path} is not executable"
    shebang = path.read_text().splitlines()[0]
    assert shebang.startswith("#!")
    interpreter = shebang[2:].strip().split()[0]
    assert Path(interpreter).exists(), f"{exe}: interpreter {interpreter} does not exist"


def test_quad_gait_on_path():
    found = shutil.which("quad-gait")
    assert found is not None, "quad-gait not on PATH (scripts/with_env.sh adds it)"
    assert Path(found).name == "quad-gait"


# --------------------------------------------------------------------------
# (c) architecture: the algorithm core is ROS-free
# --------------------------------------------------------------------------

ROS_PACKAGE = PACKAGE_NAME + ".ros"
"""The one subpackage allowed to touch rclpy and message packages."""


def is_forbidden_import(top_level: str) -> bool:
    """ROS client library and message packages (std_msgs, quad_gait_msgs, ...)."""
    return (
        top_level == "rclpy"
        or top_level.endswith("_msgs")
        or top_level in {"builtin_interfaces", "rcl_interfaces"}
    )


def _resolve(module_package: str, level: int, name: str | None) -> str:
    """The absolute name of ``from <level dots><name>`` inside ``module_package``."""
    base = module_package.split(".")
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def ros_imports(source: str, module_package: str = PACKAGE_NAME) -> list[tuple[int, str]]:
    """Find ROS imports in ``source`` of a module in ``module_package``: (line, module) pairs.

    Reports every import (anywhere, also inside functions) of rclpy, a message package, or a
    module of the package's ``ros`` subpackage (which would pull ROS in transitively).
    """
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                names = [node.module or ""]
            else:
                base = _resolve(module_package, node.level, node.module)
                names = [base] if node.module else [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in names:
            if (
                is_forbidden_import(name.split(".")[0])
                or name == ROS_PACKAGE
                or name.startswith(ROS_PACKAGE + ".")
            ):
                found.append((node.lineno, name))
    return sorted(found)


def test_ros_import_checker_detects_violations():
    src = (
        "import numpy as np\n"
        "import rclpy.node\n"
        "from std_msgs.msg import Header\n"
        "from quad_gait_msgs.msg import GaitPlan\n"
        "from ..ros import conversions\n"
        "from ..ros.nodes.planner import main\n"
        "from .bezier import Bezier\n"
        "from quad_gait_planner.ros.recording import McapRecorder\n"
        "def f():\n"
        "    from geometry_msgs.msg import Pose\n"
        "    from ..ros.nodes import plant\n"
    )
    assert ros_imports(src, "quad_gait_planner.gait") == [
        (2, "rclpy.node"),
        (3, "std_msgs.msg"),
        (4, "quad_gait_msgs.msg"),
        (5, "quad_gait_planner.ros"),
        (6, "quad_gait_planner.ros.nodes.planner"),
        (8, "quad_gait_planner.ros.recording"),
        (10, "geometry_msgs.msg"),
        (11, "quad_gait_planner.ros.nodes"),
    ]
    assert (
        ros_imports(
            "import numpy\nfrom .zmp import zmp\nfrom ..model import dh\n",
            "quad_gait_planner.gait",
        )
        == []
    )


def _package_modules() -> list[Path]:
    return sorted(p for p in PACKAGE_DIR.rglob("*.py") if "__pycache__" not in p.parts)


def test_package_modules_found():
    assert PACKAGE_DIR / "__init__.py" in _package_modules()


def test_algorithm_core_is_ros_free():
    violations = []
    ros_dir = PACKAGE_DIR / "ros"
    for path in _package_modules():
        if ros_dir in path.parents:
            continue
        package = ".".join(path.relative_to(REPO_ROOT).parent.parts)
        for lineno, name in ros_imports(path.read_text(encoding="utf-8"), package):
            violations.append(f"{path.relative_to(REPO_ROOT)}:{lineno}: imports {name}")
    assert not violations, (
        "only quad_gait_planner/ros/ may import rclpy, message packages or its own modules:\n"
        + "\n".join(violations)
    )
