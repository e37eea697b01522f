"""The nodes' parameters have one source, each node's ``PARAMETERS`` (ParameterSpec tuples); the
default parameters files ``config/<node>.yaml`` and the parameter tables of ``docs/parameters.md``
are rendered
from them.  ``test/test_parameter_files.py`` checks that the committed files equal the rendering.

    scripts/with_env.sh python -m quad_gait_planner.ros.parameter_files --write
"""

from __future__ import annotations

import argparse
import re
import sys
import textwrap
from pathlib import Path
from typing import Sequence

import yaml

from .parameters import ParameterSpec
from .parameters import type_name as value_type_name

REPO_ROOT = Path(__file__).resolve().parents[2]
WIDTH = 99
"""Line length of the rendered files (ament's flake8 limit)."""


PARAMETERS_DOCUMENT = "docs/parameters.md"
"""The document (relative to the repository) that holds the nodes' parameter tables."""


def node_parameters() -> dict[str, tuple[ParameterSpec, ...]]:
    """Each node's declared parameters, by node name."""
    from .nodes import (
        planner,
        plant,
        viewer,
    )  # the nodes import the whole planner: only when asked

    return {"planner": planner.PARAMETERS, "plant": plant.PARAMETERS, "viewer": viewer.PARAMETERS}


def yaml_value(value) -> str:
    """A scalar as YAML writes it (``""`` for an empty string)."""
    return yaml.safe_dump(value, default_flow_style=True).splitlines()[0]


def bounds(spec: ParameterSpec) -> str:
    """The accepted values: a range, a choice, or empty."""
    if spec.choices:
        return "one of " + ", ".join(spec.choices)
    if spec.low is not None:
        return f"range {spec.low:g} .. {spec.high:g}"
    return ""


def type_name(spec: ParameterSpec) -> str:
    """The ROS parameter type of a spec's default."""
    return value_type_name(spec.default)


def when_set(spec: ParameterSpec) -> str:
    """When the parameter can be set: ``runtime`` (also while the node runs) or ``start-up``
    (read-only afterwards)."""
    return "runtime" if spec.runtime else "start-up"


def render_yaml(node: str, specs: Sequence[ParameterSpec]) -> str:
    """``config/<node>.yaml``: every parameter at its default, its description as a comment."""
    lines = [
        f"# Parameters of the {node} node at their defaults (ros2 run quad_gait_planner {node}",
        "# --ros-args --params-file FILE).  Rendered from PARAMETERS in",
        f"# quad_gait_planner/ros/nodes/{node}.py by",
        "# `scripts/with_env.sh python -m quad_gait_planner.ros.parameter_files --write`.",
        f"{node}:",
        "  ros__parameters:",
    ]
    for spec in specs:
        accepted = bounds(spec)
        comment = spec.description + (f"; {accepted}" if accepted else "")
        lines += textwrap.wrap(
            comment, WIDTH - 6, initial_indent="    # ", subsequent_indent="    # "
        )
        lines.append(f"    {spec.name}: {yaml_value(spec.default)}")
    return "\n".join(lines) + "\n"


def render_table(specs: Sequence[ParameterSpec]) -> str:
    """The Markdown table of one node's parameters; its ``set`` column says whether a
    parameter can be set while the node runs (``runtime``) or only at ``start-up``."""
    rows = [
        "| parameter | type | default | accepted | set | description |",
        "|---|---|---|---|---|---|",
    ]
    for spec in specs:
        description = spec.description.replace("|", "\\|")
        rows.append(
            f"| `{spec.name}` | {type_name(spec)} | `{yaml_value(spec.default)}` | {bounds(spec)} "
            f"| {when_set(spec)} | {description} |"
        )
    return "\n".join(rows) + "\n"


def table_marker(node: str) -> re.Pattern:
    """The parameters document's block between ``<!-- parameters: node -->`` and
    ``<!-- end parameters -->``."""
    return re.compile(rf"(<!-- parameters: {node} -->\n)(.*?)(<!-- end parameters -->)", re.S)


def document_table(document: str, node: str) -> str | None:
    """The table in the parameters document's block of a node, or None when it has none."""
    found = table_marker(node).search(document)
    return None if found is None else found.group(2)


def write(root: Path = REPO_ROOT) -> list[Path]:
    """Render every node's config file and parameter table into ``root``; the files changed."""
    changed = []
    readme_path = root / PARAMETERS_DOCUMENT
    readme = readme_path.read_text()
    for node, specs in node_parameters().items():
        path = root / "config" / f"{node}.yaml"
        text = render_yaml(node, specs)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
            changed.append(path)
        readme = table_marker(node).sub(
            lambda found: found.group(1) + render_table(specs) + found.group(3), readme
        )
    if readme != readme_path.read_text():
        readme_path.write_text(readme)
        changed.append(readme_path)
    return changed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="parameter_files", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--write",
        action="store_true",
        help="rewrite config/*.yaml and docs/parameters.md's tables",
    )
    args = parser.parse_args(argv)
    if not args.write:
        for node, specs in node_parameters().items():
            print(render_yaml(node, specs))
        return 0
    for path in write():
        print(f"wrote {path.relative_to(REPO_ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
