"""Parameters set while a node runs: ``declare`` keeps its dict current, validates every request
as a whole, calls ``on_change``, and leaves read-only parameters to rclpy's refusal.

A toy node declares a runtime double with a range, a runtime string with choices, a runtime
integer with a ``check`` and a read-only string; a second node in the same private-domain
context sets them through the parameter services (rclpy's AsyncParameterClient).
"""

from __future__ import annotations

import itertools
import re
import sys
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from quad_gait_planner.ros.parameter_files import node_parameters, render_table, render_yaml
from quad_gait_planner.ros.parameters import (
    READ_ONLY,
    ParameterSpec,
    declare,
    problem,
    run_node,
)
from ros_harness import domain_id

pytestmark = pytest.mark.ros

SERVICE_DEADLINE = 20.0  # [s] discovery of the parameter services, then each answer


def even(value: int) -> str | None:
    return None if value % 2 == 0 else f"{value} is odd (must be even)"


SPECS = (
    ParameterSpec("margin", 0.05, "a margin [m]", 0.0, 0.2, runtime=True),
    ParameterSpec("mode", "A", "a mode", choices=("A", "B", "C"), runtime=True),
    ParameterSpec("count", 4, "a count", 1, 100, runtime=True, check=even),
    ParameterSpec("label", "fixed", "a read-only label"),
)
DEFAULTS = {spec.name: spec.default for spec in SPECS}


class Toy(Node):
    """A node with the specs above; records each on_change call and the dict it saw then."""

    def __init__(self, name: str, context) -> None:
        super().__init__(name, context=context)
        self.calls: list[dict] = []
        self.seen: list[dict] = []
        self.refusal: str | None = None
        self.values = declare(self, SPECS, self.on_change)

    def on_change(self, changed: dict) -> None:
        self.calls.append(changed)
        self.seen.append(dict(self.values))
        if self.refusal is not None:
            raise ValueError(self.refusal)


@pytest.fixture(scope="module")
def ros():
    """A private context with an executor; nodes are added per test."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        patch.delenv("ROS_STATIC_PEERS", raising=False)
        context = rclpy.context.Context()
        rclpy.init(context=context, domain_id=domain_id(131))
        executor = SingleThreadedExecutor(context=context)
        client_node = rclpy.create_node("runtime_parameters_client", context=context)
        executor.add_node(client_node)
        try:
            yield context, executor, client_node
        finally:
            executor.shutdown()
            client_node.destroy_node()
            rclpy.shutdown(context=context)


NAMES = itertools.count()


class Remote:
    """A toy node and a parameter client of it on the client node."""

    def __init__(self, ros) -> None:
        context, self.executor, client_node = ros
        self.toy = Toy(f"runtime_parameters_toy_{next(NAMES)}", context)
        self.executor.add_node(self.toy)
        self.client = AsyncParameterClient(client_node, self.toy.get_name())
        self.wait(self.client.services_are_ready, "the toy node's parameter services")

    def wait(self, predicate, what: str) -> None:
        end = time.monotonic() + SERVICE_DEADLINE
        while not predicate():
            if time.monotonic() > end:
                pytest.fail(f"timed out after {SERVICE_DEADLINE:.0f} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def answer(self, future):
        self.wait(future.done, "an answer of the toy node")
        return future.result()

    def set(self, name: str, value):
        """The SetParametersResult of setting one parameter through /set_parameters."""
        (result,) = self.answer(self.client.set_parameters([Parameter(name, value=value)])).results
        return result

    def set_atomically(self, values: dict):
        parameters = [Parameter(name, value=value) for name, value in values.items()]
        return self.answer(self.client.set_parameters_atomically(parameters)).result

    def node_value(self, name: str):
        return self.toy.get_parameter(name).value

    def close(self) -> None:
        self.executor.remove_node(self.toy)
        self.toy.destroy_node()


@pytest.fixture
def remote(ros):
    made = Remote(ros)
    try:
        yield made
    finally:
        made.close()


def test_a_valid_value_is_taken_and_passed_to_on_change(remote):
    assert remote.toy.values == DEFAULTS
    result = remote.set("margin", 0.12)
    assert result.successful, result.reason
    assert remote.toy.values == dict(DEFAULTS, margin=0.12)
    assert remote.toy.calls == [{"margin": 0.12}]
    assert remote.toy.seen == [dict(DEFAULTS, margin=0.12)]  # the dict is current in on_change
    assert remote.node_value("margin") == 0.12


def test_setting_the_current_value_calls_no_on_change(remote):
    result = remote.set("mode", "A")
    assert result.successful, result.reason
    assert remote.toy.calls == []


def test_on_change_gets_only_the_values_that_change(remote):
    result = remote.set_atomically({"margin": 0.1, "mode": "A", "count": 4})
    assert result.successful, result.reason
    assert remote.toy.calls == [{"margin": 0.1}]
    assert remote.toy.values == dict(DEFAULTS, margin=0.1)


def test_a_value_out_of_range_is_refused_naming_parameter_and_range(remote):
    result = remote.set("margin", 0.5)
    assert not result.successful
    # rclpy checks the descriptor's range before any callback, with its own reason.
    assert re.search(r"\bmargin\b.*\b0\.0\b.*\b0\.2\b.*\b0\.5\b", result.reason), result.reason
    assert remote.toy.values == DEFAULTS
    assert remote.toy.calls == []
    assert remote.node_value("margin") == 0.05


def test_an_integer_out_of_range_is_refused(remote):
    result = remote.set("count", 102)
    assert not result.successful
    assert re.search(r"\bcount\b.*\b1\b.*\b100\b", result.reason), result.reason
    assert remote.toy.values == DEFAULTS


def test_a_value_not_among_the_choices_is_refused_naming_them(remote):
    result = remote.set("mode", "Z")
    assert not result.successful
    assert result.reason == "mode: 'Z' is not one of A, B, C"
    assert remote.toy.values == DEFAULTS
    assert remote.toy.calls == []
    assert remote.node_value("mode") == "A"


def test_a_value_failing_its_check_is_refused_with_the_checks_reason(remote):
    result = remote.set("count", 5)
    assert not result.successful
    assert result.reason == "count: 5 is odd (must be even)"
    assert remote.toy.values == DEFAULTS
    result = remote.set("count", 6)
    assert result.successful, result.reason
    assert remote.toy.values["count"] == 6
    assert remote.toy.calls == [{"count": 6}]


@pytest.mark.parametrize(
    "name, value", [("margin", "wide"), ("margin", 1), ("mode", 2.0), ("count", True)]
)
def test_a_value_of_the_wrong_type_is_refused(remote, name, value):
    result = remote.set(name, value)
    assert not result.successful
    assert "type" in result.reason.lower(), result.reason
    assert remote.toy.values == DEFAULTS
    assert remote.toy.calls == []
    assert remote.node_value(name) == DEFAULTS[name]


def test_a_read_only_parameter_is_refused_as_read_only(remote):
    result = remote.set("label", "changed")
    assert not result.successful
    assert result.reason == "Trying to set a read-only parameter: label."  # rclpy's refusal
    assert remote.toy.values == DEFAULTS
    assert remote.toy.calls == []
    assert remote.node_value("label") == "fixed"


def test_a_batch_with_one_bad_value_changes_nothing(remote):
    for bad in ({"mode": "Z"}, {"count": 7}, {"margin": 0.3}, {"label": "x"}):
        result = remote.set_atomically({"margin": 0.1, "count": 8, **bad})
        assert not result.successful, bad
        assert remote.toy.values == DEFAULTS, bad
        assert remote.toy.calls == [], bad
        assert [remote.node_value(name) for name in ("margin", "count")] == [0.05, 4], bad
    result = remote.set_atomically({"margin": 0.1, "count": 8, "mode": "C"})
    assert result.successful, result.reason
    assert remote.toy.values == dict(DEFAULTS, margin=0.1, count=8, mode="C")
    assert remote.toy.calls == [{"margin": 0.1, "count": 8, "mode": "C"}]


def test_a_value_error_of_on_change_refuses_with_its_message_and_restores(remote):
    remote.toy.refusal = "margin 0.15 would put the ZMP outside the feet"
    result = remote.set_atomically({"margin": 0.15, "mode": "B"})
    assert not result.successful
    assert result.reason == "margin 0.15 would put the ZMP outside the feet"
    assert remote.toy.calls == [{"margin": 0.15, "mode": "B"}]
    assert remote.toy.values == DEFAULTS
    assert [remote.node_value(name) for name in ("margin", "mode")] == [0.05, "A"]
    remote.toy.refusal = None
    result = remote.set("margin", 0.15)
    assert result.successful, result.reason
    assert remote.toy.values == dict(DEFAULTS, margin=0.15)


def test_parameters_of_others_pass_through(remote):
    result = remote.set("use_sim_time", True)
    assert result.successful, result.reason
    assert remote.node_value("use_sim_time") is True
    assert remote.toy.values == DEFAULTS
    assert remote.toy.calls == []


def test_descriptors_say_which_parameters_are_read_only(remote):
    described = {
        d.name: d
        for d in remote.answer(remote.client.describe_parameters(list(DEFAULTS))).descriptors
    }
    assert {name: d.read_only for name, d in described.items()} == {
        "margin": False,
        "mode": False,
        "count": False,
        "label": True,
    }
    assert described["label"].additional_constraints == READ_ONLY
    assert described["mode"].additional_constraints == "one of ['A', 'B', 'C']"
    assert described["margin"].additional_constraints == ""


def test_problem_names_the_parameter_and_what_is_wrong():
    margin, mode, count, label = SPECS
    assert problem(margin, 0.2) is None and problem(margin, 0.0) is None
    assert problem(margin, 0.5) == "margin: 0.5 is outside [0, 0.2]"
    assert problem(margin, "wide") == "margin: 'wide' has type string, declared double"
    assert problem(margin, 1) == "margin: 1 has type integer, declared double"
    assert problem(count, True) == "count: True has type bool, declared integer"
    assert problem(count, 0) == "count: 0 is outside [1, 100]"
    assert problem(count, 3) == "count: 3 is odd (must be even)"
    assert problem(mode, "Z") == "mode: 'Z' is not one of A, B, C"
    assert problem(label, "anything") is None


def test_a_start_up_value_failing_its_check_stops_the_declaration(ros):
    context = ros[0]
    node = rclpy.create_node(
        "runtime_parameters_start_up",
        context=context,
        parameter_overrides=[Parameter("count", value=3)],
    )
    try:
        with pytest.raises(ValueError, match=r"^parameter count: 3 is odd \(must be even\)$"):
            declare(node, SPECS)
    finally:
        node.destroy_node()


def test_the_readme_table_says_when_each_parameter_is_set():
    rows = render_table(SPECS).splitlines()
    assert rows[0] == "| parameter | type | default | accepted | set | description |"
    assert rows[1] == "|---|---|---|---|---|---|"
    assert rows[2] == "| `margin` | double | `0.05` | range 0 .. 0.2 | runtime | a margin [m] |"
    assert rows[5] == "| `label` | string | `fixed` |  | start-up | a read-only label |"
    assert "runtime" not in render_yaml("toy", SPECS)  # the parameters file is unchanged


def test_every_node_default_is_accepted_by_its_own_spec():
    for node, specs in node_parameters().items():
        for spec in specs:
            assert problem(spec, spec.default) is None, f"{node}: {spec.name}"


def test_an_unexpected_start_up_failure_is_one_line_and_exit_code_2(capfd):
    """Whatever start-up raises (not only the ValueErrors of bad parameters) is one line."""

    def broken_node():
        raise RuntimeError("the model\n  could not be built")

    hook = sys.unraisablehook
    try:
        with pytest.raises(SystemExit) as exit:
            run_node(broken_node, "planner", ["planner"])
    finally:
        sys.unraisablehook = hook
    assert exit.value.code == 2
    assert capfd.readouterr().err.strip() == (
        "[planner] start-up failed: RuntimeError: the model could not be built"
    )
