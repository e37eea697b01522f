"""The launch file launch/quad_gait.launch.py names what the build really installs.

``launch`` and ``launch_ros`` are not on PyPI, so the launch file is read with ``ast``, never
imported.  Guarded: every ``Node(executable=...)`` is a console script of setup.py that the
build installed where ``ros2 run`` / launch_ros look (``<prefix>/lib/quad_gait_planner``);
every config file it reads exists in ``config/`` and in the installed share directory; every
``name=`` is a node-name key of that config file (the files are keyed by node name, not
``/**``) and the section the launch file reads; every ``LaunchConfiguration`` is declared with
``DeclareLaunchArgument`` (and every declared argument is used), with the config files'
default where the argument sets a parameter; the launch file itself is installed.  Renaming an
executable, a node or a config file on one side only fails here.

Run inside the project environment after ``make build`` (``scripts/with_env.sh pytest``).
"""

from __future__ import annotations

import ast
import os
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE_NAME = "quad_gait_planner"
LAUNCH_FILE = REPO_ROOT / "launch" / "quad_gait.launch.py"
CONFIG_DIR = REPO_ROOT / "config"
EXPECTED_EXECUTABLES = {"planner", "plant", "viewer"}


@dataclass
class LaunchNode:
    line: int
    package: str | None
    executable: str | None
    name: str | None
    config_files: list[str] = field(default_factory=list)
    """``*.yaml`` string constants inside ``parameters=``."""
    config_sections: list[tuple[str, str]] = field(default_factory=list)
    """(file, key) of every call inside ``parameters=`` that is given a yaml file and a key."""
    parameter_arguments: dict[str, str] = field(default_factory=dict)
    """parameter name -> launch argument, for ``{"p": ...LaunchConfiguration("arg")...}``."""


def _call_name(node: ast.Call) -> str | None:
    if isinstance(node.func, ast.Name):
        return node.func.id
    if isinstance(node.func, ast.Attribute):
        return node.func.attr
    return None


def _string(node: ast.AST | None, constants: dict[str, str]) -> str | None:
    """A string constant, or a module-level name bound to one; None otherwise."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.Name):
        return constants.get(node.id)
    return None


def _module_constants(tree: ast.Module) -> dict[str, str]:
    constants = {}
    for statement in tree.body:
        if isinstance(statement, ast.Assign) and isinstance(statement.value, ast.Constant):
            for target in statement.targets:
                if isinstance(target, ast.Name) and isinstance(statement.value.value, str):
                    constants[target.id] = statement.value.value
    return constants


def _launch_configurations(node: ast.AST, constants: dict[str, str]) -> list[str]:
    return [
        _string(call.args[0], constants) or "<not a constant>"
        for call in ast.walk(node)
        if isinstance(call, ast.Call) and _call_name(call) == "LaunchConfiguration" and call.args
    ]


def _launch_node(call: ast.Call, constants: dict[str, str]) -> LaunchNode:
    keywords = {keyword.arg: keyword.value for keyword in call.keywords}
    result = LaunchNode(
        line=call.lineno,
        package=_string(keywords.get("package"), constants),
        executable=_string(keywords.get("executable"), constants),
        name=_string(keywords.get("name"), constants),
    )
    parameters = keywords.get("parameters")
    if parameters is None:
        return result
    for item in ast.walk(parameters):
        text = _string(item, constants) if isinstance(item, (ast.Constant, ast.Name)) else None
        if text is not None and text.endswith(".yaml"):
            result.config_files.append(text)
        if isinstance(item, ast.Call):
            args = [_string(arg, constants) for arg in item.args]
            files = [arg for arg in args if arg is not None and arg.endswith(".yaml")]
            keys = [arg for arg in args if arg is not None and not arg.endswith(".yaml")]
            result.config_sections += [(file, key) for file in files for key in keys]
        if isinstance(item, ast.Dict):
            for key, value in zip(item.keys, item.values):
                name = _string(key, constants)
                used = _launch_configurations(value, constants)
                if name is not None and len(used) == 1:
                    result.parameter_arguments[name] = used[0]
    return result


@dataclass
class LaunchFile:
    nodes: list[LaunchNode]
    declared: dict[str, str | None]
    """argument name -> its default_value (None: no constant default)."""
    used: set[str]
    functions: set[str]


def parse_launch_file(source: str) -> LaunchFile:
    tree = ast.parse(source)
    constants = _module_constants(tree)
    nodes, declared = [], {}
    for call in ast.walk(tree):
        if not isinstance(call, ast.Call):
            continue
        if _call_name(call) == "Node":
            nodes.append(_launch_node(call, constants))
        elif _call_name(call) == "DeclareLaunchArgument":
            keywords = {keyword.arg: keyword.value for keyword in call.keywords}
            name = _string(call.args[0] if call.args else keywords.get("name"), constants)
            default = call.args[1] if len(call.args) > 1 else keywords.get("default_value")
            declared[name or "<not a constant>"] = _string(default, constants)
    return LaunchFile(
        nodes=sorted(nodes, key=lambda node: node.line),
        declared=declared,
        used=set(_launch_configurations(tree, constants)),
        functions={
            statement.name for statement in tree.body if isinstance(statement, ast.FunctionDef)
        },
    )


def console_scripts() -> set[str]:
    """The console script names in setup.py's ``entry_points``, read with ``ast``."""
    tree = ast.parse((REPO_ROOT / "setup.py").read_text(encoding="utf-8"))
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and _call_name(call) == "setup":
            for keyword in call.keywords:
                if keyword.arg == "entry_points":
                    entry_points = ast.literal_eval(keyword.value)
                    return {spec.split("=")[0].strip() for spec in entry_points["console_scripts"]}
    raise AssertionError("setup.py: no setup(entry_points=...) found")


def _config(file_name: str) -> dict:
    return yaml.safe_load((CONFIG_DIR / file_name).read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def launch() -> LaunchFile:
    assert LAUNCH_FILE.is_file(), f"{LAUNCH_FILE} missing"
    return parse_launch_file(LAUNCH_FILE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def prefix() -> Path:
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(PACKAGE_NAME))


@pytest.fixture(scope="module")
def share() -> Path:
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(PACKAGE_NAME))


def test_parser_reads_a_launch_file():
    source = (
        "PKG = 'p'\n"
        "def generate_launch_description():\n"
        "    return LaunchDescription([\n"
        "        DeclareLaunchArgument('a', default_value='1'),\n"
        "        Node(package=PKG, executable='x', name='n',\n"
        "             parameters=[load('x.yaml', 'n'), {'q': LaunchConfiguration('a')}]),\n"
        "        Node(package='p', executable=exe, parameters=['/abs/y.yaml']),\n"
        "        Node(executable='z', arguments=[LaunchConfiguration('b')]),\n"
        "    ])\n"
    )
    parsed = parse_launch_file(source)
    assert parsed.declared == {"a": "1"}
    assert parsed.used == {"a", "b"}
    assert parsed.functions == {"generate_launch_description"}
    first, second, third = parsed.nodes
    assert (first.package, first.executable, first.name) == ("p", "x", "n")
    assert first.config_files == ["x.yaml"]
    assert first.config_sections == [("x.yaml", "n")]
    assert first.parameter_arguments == {"q": "a"}
    assert (second.executable, second.name, second.config_files) == (None, None, ["/abs/y.yaml"])
    assert (third.package, third.executable, third.config_files) == (None, "z", [])


def test_launch_file_defines_generate_launch_description(launch):
    assert "generate_launch_description" in launch.functions


def test_launch_file_starts_planner_plant_and_viewer(launch):
    found = sorted(str(node.executable) for node in launch.nodes)
    assert found == sorted(
        EXPECTED_EXECUTABLES
    ), f"expected one Node each for {sorted(EXPECTED_EXECUTABLES)}, found {found}"
    for node in launch.nodes:
        assert node.package == PACKAGE_NAME, f"line {node.line}: package={node.package!r}"
        assert node.name is not None, f"line {node.line}: name= must be a string constant"


def test_executables_are_declared_console_scripts(launch):
    declared = console_scripts()
    for node in launch.nodes:
        assert node.executable in declared, (
            f"line {node.line}: executable={node.executable!r} is not a console script of "
            f"setup.py ({sorted(declared)})"
        )


def test_executables_are_installed_where_ros2_run_looks(launch, prefix):
    for node in launch.nodes:
        path = prefix / "lib" / PACKAGE_NAME / str(node.executable)
        assert path.is_file(), f"line {node.line}: {path} missing (make build)"
        assert os.access(path, os.X_OK), f"{path} is not executable"


def test_config_files_exist_in_source_and_install(launch, share):
    for node in launch.nodes:
        assert node.config_files, f"line {node.line}: {node.executable} reads no config file"
        for file_name in node.config_files:
            assert "/" not in file_name, f"line {node.line}: {file_name}: name it inside config/"
            assert (CONFIG_DIR / file_name).is_file(), f"line {node.line}: config/{file_name}"
            installed = share / "config" / file_name
            assert installed.is_file(), f"line {node.line}: {installed} missing (make build)"


def test_node_names_match_config_keys(launch):
    for node in launch.nodes:
        for file_name in node.config_files:
            keys = set(_config(file_name))
            if keys <= {"/**"}:
                continue
            assert node.name in keys, (
                f"line {node.line}: name={node.name!r} is not a key of config/{file_name} "
                f"({sorted(keys)}): its parameters would not apply"
            )
        for file_name, key in node.config_sections:
            assert (
                key == node.name
            ), f"line {node.line}: node {node.name!r} reads section {key!r} of {file_name}"
            assert "ros__parameters" in _config(file_name)[key]


def test_launch_arguments_are_declared_and_used(launch):
    undeclared = launch.used - set(launch.declared)
    assert not undeclared, f"LaunchConfiguration of undeclared arguments: {sorted(undeclared)}"
    unused = set(launch.declared) - launch.used
    assert not unused, f"declared but never used: {sorted(unused)}"
    assert {"robot", "real_time", "namespace"} <= set(launch.declared)


def test_argument_defaults_are_the_config_defaults(launch):
    checked = set()
    for node in launch.nodes:
        for parameter, argument in node.parameter_arguments.items():
            default = launch.declared.get(argument)
            for file_name in node.config_files:
                values = _config(file_name).get(node.name, {}).get("ros__parameters", {})
                if parameter in values:
                    assert yaml.safe_load(str(default)) == values[parameter], (
                        f"argument {argument} defaults to {default!r}, config/{file_name} "
                        f"sets {parameter}: {values[parameter]!r}"
                    )
                    checked.add(argument)
    assert {"robot", "real_time"} <= checked


def test_launch_file_is_installed(share):
    installed = share / "launch" / LAUNCH_FILE.name
    assert installed.is_file(), f"{installed} missing (setup.py data_files, then make build)"
    assert installed.read_bytes() == LAUNCH_FILE.read_bytes()
