"""What the nodes share: declared, described and bounded ROS parameters
(generate_parameter_library's discipline), some of them settable while the node runs, the
default parameters file, and ``main``.

rclpy enforces the declared types, ranges and read-only flags itself; ``declare`` adds the checks
rclpy cannot express (choices, a spec's ``check``) and keeps the values of the parameters that
may be set while the node runs (``ParameterSpec.runtime``) current.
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
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

READ_ONLY = "read-only: fixed at start-up (restart the node to change it)"
"""The descriptor's ``additional_constraints`` of a parameter that is not ``runtime``."""


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default, description, and bounds (numbers) or choices (strings).

    ``runtime``: the parameter may be set while the node runs (otherwise it is read-only, fixed
    at start-up).  ``check(value)``: an extra rule, applied at start-up and to every new value;
    it returns why the value is not accepted (``declare`` puts the parameter's name in front) or
    None.
    """

    name: str
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    choices: Optional[tuple[str, ...]] = None
    runtime: bool = False
    check: Optional[Callable[[Any], Optional[str]]] = None


_TYPE_NAMES = ((bool, "bool"), (int, "integer"), (float, "double"), (str, "string"))


def type_name(value: Any) -> str:
    """The ROS parameter type of a Python value (bool, integer, double, string), else the
    Python type's name."""
    for kind, name in _TYPE_NAMES:
        if isinstance(value, kind):
            return name
    return type(value).__name__


def _number(value: float) -> str:
    return f"{value:.15g}"


def problem(spec: ParameterSpec, value: Any) -> Optional[str]:
    """Why ``value`` is not accepted for ``spec`` (a reason starting with the parameter's name:
    its type, range, choices or ``check``), or None when it is."""
    if type_name(value) != type_name(spec.default):
        return (
            f"{spec.name}: {value!r} has type {type_name(value)}, declared "
            f"{type_name(spec.default)}"
        )
    if spec.low is not None and not spec.low <= value <= spec.high:
        return f"{spec.name}: {value} is outside [{_number(spec.low)}, {_number(spec.high)}]"
    if spec.choices and value not in spec.choices:
        return f"{spec.name}: {value!r} is not one of {', '.join(spec.choices)}"
    if spec.check is not None:
        reason = spec.check(value)
        if reason is not None:
            return f"{spec.name}: {reason}"
    return None


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The ROS descriptor of a spec: description, type, range, choices and read-only flag."""
    constraints = [f"one of {list(spec.choices)}"] if spec.choices else []
    if not spec.runtime:
        constraints.append(READ_ONLY)
    described = ParameterDescriptor(
        description=spec.description,
        read_only=not spec.runtime,
        additional_constraints="; ".join(constraints),
    )
    if isinstance(spec.default, bool):
        described.type = ParameterType.PARAMETER_BOOL
    elif isinstance(spec.default, int):
        described.type = ParameterType.PARAMETER_INTEGER
        described.integer_range = [
            IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)
        ]
    elif isinstance(spec.default, float):
        described.type = ParameterType.PARAMETER_DOUBLE
        described.floating_point_range = [
            FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)
        ]
    else:
        described.type = ParameterType.PARAMETER_STRING
    return described


def declare(
    node: Node,
    specs: tuple[ParameterSpec, ...],
    on_change: Optional[Callable[[dict[str, Any]], None]] = None,
) -> dict[str, Any]:
    """Declare every parameter with its descriptor and return the validated values.

    Raises ValueError naming the parameter when a value is out of its bounds or choices or fails
    its ``check``.

    When some specs are ``runtime``, one on-set-parameters callback keeps the returned dict
    current.  rclpy rejects a wrong type, a number out of range and a read-only parameter before
    the callback runs (with its own reasons); the callback rejects a whole request when any of
    its values fails ``problem`` (reason: the first failure), so nothing is half applied.  An
    accepted request updates the dict, then calls ``on_change`` with the parameters whose values
    changed (name -> new value; not called when none did); a ValueError from ``on_change``
    rejects the request with its message and restores the dict.  Parameters not in ``specs``
    (``use_sim_time``, another ``declare``'s) are left to their own checks.  rclpy calls the
    newest on-set-parameters callback first: one added before ``declare`` runs after this one,
    and if it rejects a request, the dict and ``on_change``'s effects stay.

    Threads: the returned dict is updated in place, by one ``dict.update`` per request (and one
    to restore it), so a reader in another thread sees each value either before or after a
    request (CPython's GIL: str keys and plain values run no Python code inside the update); a
    reader that needs several values of one request together copies them at once,
    ``dict(values)``.  While ``on_change`` runs, the dict already holds the new values.
    Requests are serialised by a lock.
    """
    values = {}
    for spec in specs:
        value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        reason = problem(spec, value)
        if reason is not None:
            raise ValueError(f"parameter {reason}")
        values[spec.name] = value
    if any(spec.runtime for spec in specs):
        node.add_on_set_parameters_callback(_RuntimeUpdate(specs, values, on_change))
    return values


class _RuntimeUpdate:
    """The on-set-parameters callback of one ``declare``: validates, updates, calls on_change."""

    def __init__(self, specs, values: dict[str, Any], on_change) -> None:
        self.specs = {spec.name: spec for spec in specs}
        self.values = values
        self.on_change = on_change
        self.lock = threading.RLock()

    def __call__(self, parameters: list[Parameter]) -> SetParametersResult:
        with self.lock:
            requested = {}
            for parameter in parameters:
                spec = self.specs.get(parameter.name)
                if spec is None:
                    continue
                if not spec.runtime:  # rclpy refuses read-only ones before this callback
                    return SetParametersResult(
                        successful=False, reason=f"{spec.name}: {READ_ONLY}"
                    )
                reason = problem(spec, parameter.value)
                if reason is not None:
                    return SetParametersResult(successful=False, reason=reason)
                requested[spec.name] = parameter.value
            changed = {
                name: value for name, value in requested.items() if value != self.values[name]
            }
            if changed:
                previous = {name: self.values[name] for name in changed}
                self.values.update(changed)
                try:
                    if self.on_change is not None:
                        self.on_change(dict(changed))
                except ValueError as error:
                    self.values.update(previous)
                    return SetParametersResult(successful=False, reason=_one_line(error))
                except BaseException:
                    self.values.update(previous)
                    raise
            return SetParametersResult(successful=True)


def with_default_parameters(argv: list[str], node_name: str) -> list[str]:
    """argv plus the installed config/<node_name>.yaml when no parameters file is given."""
    if "--params-file" in argv:
        return argv
    path = f"{get_package_share_directory('quad_gait_planner')}/config/{node_name}.yaml"
    if "--ros-args" in argv:
        index = argv.index("--ros-args") + 1
        return argv[:index] + ["--params-file", path] + argv[index:]
    return argv + ["--ros-args", "--params-file", path]


STARTUP_STOP_DEADLINE = 0.5
"""[s] after a signal during start-up, the process ends by this time whatever it is doing (the
start-up's exception can be lost: casadi's Python wrappers swallow exceptions raised in them)."""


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
    prints one line naming it on stderr and exits with code 2; so does any other exception
    while the node is built (its type named).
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
    except Exception as error:  # noqa: BLE001 - what start-up could not build, in one line too
        if node is not None:
            raise
        line = f"{type(error).__name__}: {_one_line(error)}"
        print(f"[{node_name}] start-up failed: {line}", file=sys.stderr, flush=True)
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
    abandoned_start = node is None and stop.is_set()
    if abandoned_start or (node is not None and getattr(node, "abandoned_work", False)):
        # A worker thread is still inside a solve (C++): the interpreter's normal exit would
        # destroy C++ statics under it ("pure virtual method called", SIGABRT).  An abandoned
        # start-up's half-built models would take the interpreter's teardown up to a second to
        # free.  Everything is closed by now.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    if code:
        raise SystemExit(code)
