"""package.xml declares every package that quad_gait_planner/ and test/ import.

rosdep and a ROS 2 binary install only provide what package.xml names, so an import that is not
declared works here (the venv has it) and fails on a ROS machine.  Every module is read with
``ast``: the top-level names of its absolute imports (anywhere, also inside functions and
``try``), leaving out relative imports, the standard library, quad_gait_planner itself and
test/'s own helper modules.  IMPORT_TO_ROSDEP maps each name to its rosdep key; a name missing
from it fails.  The package's imports must be ``<depend>`` or ``<exec_depend>``; test/'s also
may be ``<test_depend>``.  package.xml must stay a valid format 3 manifest that catkin_pkg
(hence colcon) accepts.
"""

from __future__ import annotations

import ast
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE_NAME = "quad_gait_planner"
PACKAGE_DIR = REPO_ROOT / PACKAGE_NAME
TEST_DIR = REPO_ROOT / "test"
PACKAGE_XML = REPO_ROOT / "package.xml"

IMPORT_TO_ROSDEP = {
    # ROS 2 client library, index and interface packages: the ROS package name
    "rclpy": "rclpy",
    "ament_index_python": "ament_index_python",
    "rosidl_parser": "rosidl_parser",
    "builtin_interfaces": "builtin_interfaces",
    "rcl_interfaces": "rcl_interfaces",
    "std_msgs": "std_msgs",
    "geometry_msgs": "geometry_msgs",
    "trajectory_msgs": "trajectory_msgs",
    "visualization_msgs": "visualization_msgs",
    "nav_msgs": "nav_msgs",
    "sensor_msgs": "sensor_msgs",
    "rosgraph_msgs": "rosgraph_msgs",
    "quad_gait_msgs": "quad_gait_msgs",
    "tf2_msgs": "tf2_msgs",
    "diagnostic_msgs": "diagnostic_msgs",
    "std_srvs": "std_srvs",
    "action_msgs": "action_msgs",
    # Python libraries with rosdep keys
    "pinocchio": "pinocchio",
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "websockets": "python3-websockets",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    # pip packages (requirements.txt), python3-<pip name> as package.xml says
    "casadi": "python3-casadi",
    "example_robot_data": "python3-example-robot-data",
    "mcap": "python3-mcap",
    "mcap_ros2": "python3-mcap-ros2-support",
    "viser": "python3-viser",
    "mujoco": "python3-mujoco",
}
"""Top-level import name -> the rosdep key package.xml declares for it."""

RUNTIME_TAGS = ("depend", "exec_depend")
TEST_TAGS = RUNTIME_TAGS + ("test_depend",)


def absolute_imports(source: str) -> list[tuple[int, str]]:
    """(line, top-level name) of every absolute import in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[0]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module.split(".")[0]))
    return sorted(found)


def _is_local_test_module(name: str) -> bool:
    return (TEST_DIR / f"{name}.py").is_file() or (TEST_DIR / name / "__init__.py").is_file()


def third_party_imports(directory: Path) -> dict[str, list[str]]:
    """Import name -> the places ("path:line") that import it, for the modules under directory."""
    found: dict[str, list[str]] = {}
    for path in sorted(directory.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        for lineno, name in absolute_imports(path.read_text(encoding="utf-8")):
            if (
                name in sys.stdlib_module_names
                or name == PACKAGE_NAME
                or (directory == TEST_DIR and _is_local_test_module(name))
            ):
                continue
            found.setdefault(name, []).append(f"{path.relative_to(REPO_ROOT)}:{lineno}")
    return found


def declared_dependencies() -> dict[str, set[str]]:
    """Dependency tag -> the keys package.xml declares with it."""
    root = ET.parse(PACKAGE_XML).getroot()
    declared: dict[str, set[str]] = {}
    for element in root:
        if isinstance(element.tag, str) and element.tag.endswith("depend"):
            declared.setdefault(element.tag, set()).add((element.text or "").strip())
    return declared


def _undeclared(imports: dict[str, list[str]], tags: tuple[str, ...]) -> list[str]:
    declared = declared_dependencies()
    allowed = set().union(*(declared.get(tag, set()) for tag in tags))
    problems = []
    for name, places in sorted(imports.items()):
        key = IMPORT_TO_ROSDEP.get(name)
        if key is None:
            problems.append(
                f"import {name!r} ({places[0]}) is not in IMPORT_TO_ROSDEP: add its rosdep key "
                f"to the table in test/test_package_dependencies.py and declare it in package.xml"
            )
        elif key not in allowed:
            problems.append(
                f"import {name!r} ({places[0]}): package.xml declares {key!r} as none of "
                + ", ".join(f"<{tag}>" for tag in tags)
            )
    return problems


def test_import_scanner():
    source = (
        "from __future__ import annotations\n"
        "import os.path\n"
        "import numpy as np, rclpy.node\n"
        "from . import sibling\n"
        "from ..model import robot\n"
        "from std_msgs.msg import Header\n"
        "try:\n"
        "    import tf2_msgs.msg\n"
        "except ImportError:\n"
        "    pass\n"
        "def f():\n"
        "    from casadi import SX\n"
    )
    assert absolute_imports(source) == [
        (1, "__future__"),
        (2, "os"),
        (3, "numpy"),
        (3, "rclpy"),
        (6, "std_msgs"),
        (8, "tf2_msgs"),
        (12, "casadi"),
    ]
    assert {"__future__", "os"} <= sys.stdlib_module_names


def test_scan_finds_the_package_imports():
    imports = third_party_imports(PACKAGE_DIR)
    assert {"rclpy", "numpy", "casadi", "pinocchio"} <= set(imports)
    assert PACKAGE_NAME not in imports
    assert "ros_harness" not in third_party_imports(TEST_DIR)


def test_package_imports_are_exec_dependencies():
    problems = _undeclared(third_party_imports(PACKAGE_DIR), RUNTIME_TAGS)
    assert not problems, "\n".join(problems)


def test_test_imports_are_dependencies():
    problems = _undeclared(third_party_imports(TEST_DIR), TEST_TAGS)
    assert not problems, "\n".join(problems)


def test_package_xml_is_a_valid_format_3_manifest():
    catkin_pkg_package = pytest.importorskip("catkin_pkg.package")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        package = catkin_pkg_package.parse_package(PACKAGE_XML)
        package.validate()
    assert package.package_format == 3
    assert package.name == PACKAGE_NAME
    assert not [str(warning.message) for warning in caught]
    declared = declared_dependencies()
    assert "" not in set().union(*declared.values()), "an empty dependency element"
    tags_of: dict[str, list[str]] = {}
    for tag, keys in declared.items():
        for key in keys:
            tags_of.setdefault(key, []).append(tag)
    repeated = {key: sorted(tags) for key, tags in tags_of.items() if len(tags) > 1}
    assert not repeated, f"declared under more than one tag: {repeated}"
