"""What both nodes share at start-up: declared, described and bounded ROS parameters
(generate_parameter_library's discipline), the default parameters file, and ``main``.

rclpy enforces the ranges; ``declare`` adds the checks rclpy cannot express (choices).
"""

from __future__ import annotations

from dataclasses import dataclass
import gc
import sys
from typing import Any, Callable, Optional

import rclpy
from ament_index_python.packages import get_package_share_directory
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default, description, and bounds (numbers) or choices (strings)."""

    name: str
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    choices: Optional[tuple[str, ...]] = None


def declare(node: Node, specs: tuple[ParameterSpec, ...]) -> dict[str, Any]:
    """Declare every parameter with its descriptor and return the validated values.

    Raises ValueError naming the parameter when a value is out of its bounds or choices.
    """
    values = {}
    for spec in specs:
        descriptor = ParameterDescriptor(description=spec.description, read_only=True)
        if isinstance(spec.default, bool):
            descriptor.type = ParameterType.PARAMETER_BOOL
        elif isinstance(spec.default, int):
            descriptor.type = ParameterType.PARAMETER_INTEGER
            descriptor.integer_range = [
                IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)
            ]
        elif isinstance(spec.default, float):
            descriptor.type = ParameterType.PARAMETER_DOUBLE
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)
            ]
        else:
            descriptor.type = ParameterType.PARAMETER_STRING
            if spec.choices:
                descriptor.additional_constraints = f"one of {list(spec.choices)}"
        value = node.declare_parameter(spec.name, spec.default, descriptor).value
        if spec.low is not None and not spec.low <= value <= spec.high:
            raise ValueError(
                f"parameter {spec.name}: {value} is outside [{spec.low}, {spec.high}]"
            )
        if spec.choices and value not in spec.choices:
            raise ValueError(
                f"parameter {spec.name}: {value!r} is not one of {list(spec.choices)}"
            )
        values[spec.name] = value
    return values


def with_default_parameters(argv: list[str], node_name: str) -> list[str]:
    """argv plus the installed config/<node_name>.yaml when no parameters file is given."""
    if "--params-file" in argv:
        return argv
    path = f"{get_package_share_directory('quad_gait_planner')}/config/{node_name}.yaml"
    if "--ros-args" in argv:
        index = argv.index("--ros-args") + 1
        return argv[:index] + ["--params-file", path] + argv[index:]
    return argv + ["--ros-args", "--params-file", path]


def run_node(make_node: Callable[[], Node], node_name: str, argv: list[str] | None = None) -> None:
    """init, spin and shut down one node (its optional ``stop()`` is called before it is
    destroyed), with config/<node_name>.yaml as the default parameters."""
    rclpy.init(args=with_default_parameters(list(sys.argv if argv is None else argv), node_name))
    node = None
    try:
        node = make_node()
        # What start-up built (robot model, compiled functions, NLPs, message types) lives as long
        # as the node: frozen, the collector's full passes skip it, so that no ~25 ms pass falls
        # in the middle of answering a command.
        gc.freeze()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            getattr(node, "stop", lambda: None)()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
