"""What both nodes share at start-up: declared, described and bounded ROS parameters
(generate_parameter_library's discipline), the default parameters file, and ``main``.

rclpy enforces the ranges; ``declare`` adds the checks rclpy cannot express (choices).
"""

from __future__ import annotations

from dataclasses import dataclass
import gc
import os
import signal
import sys
import threading
from typing import Any, Callable, Optional

import rclpy
from ament_index_python.packages import get_package_share_directory
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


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


STARTUP_STOP_DEADLINE = 0.9
"""[s] after a signal during start-up, the process ends by this time whatever it is doing."""


class _Stop(BaseException):
    """Raised by the start-up signal handler: SIGINT or SIGTERM before the node is up."""


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def run_node(make_node: Callable[[], Node], node_name: str, argv: list[str] | None = None) -> None:
    """init, spin and shut down one node (its optional ``stop()`` is called before it is
    destroyed), with config/<node_name>.yaml as the default parameters.  A node whose
    ``abandoned_work`` is true after ``stop()`` (a thread still busy) ends with os._exit.

    SIGINT and SIGTERM stop it cleanly: during start-up at once; afterwards the executor's loop
    ends (within 0.1 s), then ``stop()``, the node and the context go, in that order (rclpy's own
    handlers are off: they would invalidate the context under a worker thread still publishing).
    A start-up error in the parameters or the robot (ValueError, rclpy's ParameterException)
    prints one line naming it on stderr and exits with code 2.
    """
    rclpy.init(
        args=with_default_parameters(list(sys.argv if argv is None else argv), node_name),
        signal_handler_options=SignalHandlerOptions.NO,
    )
    stop = threading.Event()

    def starting(signum, frame):  # before the node is up: abandon the start-up
        stop.set()
        # The exception may land where Python ignores it (a __del__, a weakref callback): then
        # start-up goes on, and this ends the process still within a second.
        watchdog = threading.Timer(STARTUP_STOP_DEADLINE, os._exit, (0,))
        watchdog.daemon = True
        watchdog.start()
        raise _Stop()

    def running(signum, frame):  # the node is up: let the spin loop end
        stop.set()

    def unraisable(report) -> None:  # a _Stop that Python ignores must not print a traceback
        if not isinstance(report.exc_value, _Stop):
            sys.__unraisablehook__(report)

    sys.unraisablehook = unraisable
    handled = (signal.SIGINT, signal.SIGTERM)
    previous = {signum: signal.signal(signum, starting) for signum in handled}
    node = None
    code = 0
    try:
        node = make_node()
        for signum in handled:
            signal.signal(signum, running)
        if stop.is_set():  # a signal during start-up whose exception got lost
            raise _Stop()
        # What start-up built (robot model, compiled functions, NLPs, message types) lives as long
        # as the node: frozen, the collector's full passes skip it, so that no ~25 ms pass falls
        # in the middle of answering a command.
        gc.freeze()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (_Stop, KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as error:
        print(f"[{node_name}] start-up failed: {_one_line(error)}", file=sys.stderr, flush=True)
        code = 2
    finally:
        for signum in handled:  # a second signal while stopping: ignored, the stop is under way
            signal.signal(signum, signal.SIG_IGN)
        if node is not None:
            getattr(node, "stop", lambda: None)()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if node is not None and getattr(node, "abandoned_work", False):
        # A worker thread is still inside a solve (C++): the interpreter's normal exit would
        # destroy C++ statics under it ("pure virtual method called", SIGABRT).  Everything is
        # closed by now.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    if code:
        raise SystemExit(code)
