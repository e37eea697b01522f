"""The nodes' parameters have one source: config/*.yaml and docs/parameters.md's tables are
rendered from the nodes' PARAMETERS, and the declarations load the files' values unchanged."""

from __future__ import annotations

import pytest
import yaml

from quad_gait_planner.ros.parameter_files import (
    REPO_ROOT,
    node_parameters,
    PARAMETERS_DOCUMENT,
    document_table,
    render_table,
    render_yaml,
)

NODES = node_parameters()


@pytest.mark.parametrize("node", sorted(NODES))
def test_config_file_is_the_rendered_declarations(node):
    path = REPO_ROOT / "config" / f"{node}.yaml"
    assert path.read_text() == render_yaml(node, NODES[node]), (
        f"{path.name} differs from the declarations: run "
        "scripts/with_env.sh python -m quad_gait_planner.ros.parameter_files --write"
    )


@pytest.mark.parametrize("node", sorted(NODES))
def test_config_file_holds_every_default_once(node):
    values = yaml.safe_load((REPO_ROOT / "config" / f"{node}.yaml").read_text())[node][
        "ros__parameters"
    ]
    assert values == {spec.name: spec.default for spec in NODES[node]}
    for spec in NODES[node]:
        assert type(values[spec.name]) is type(spec.default), spec.name


@pytest.mark.parametrize("node", sorted(NODES))
def test_parameters_document_table_is_the_rendered_declarations(node):
    table = document_table((REPO_ROOT / PARAMETERS_DOCUMENT).read_text(), node)
    assert table is not None, f"{PARAMETERS_DOCUMENT} has no <!-- parameters: {node} --> block"
    assert table == render_table(NODES[node])


def test_a_changed_default_is_noticed():
    spec = NODES["planner"][0]
    changed = (spec.__class__(spec.name, spec.default + "_x", spec.description),) + NODES[
        "planner"
    ][1:]
    assert render_yaml("planner", changed) != render_yaml("planner", NODES["planner"])
    assert render_table(changed) != render_table(NODES["planner"])
