"""Step-command sets and seeded command streams shared by the benchmarks and the node tests.

ROS-free: a command here is a plain ``(length [m], height [m], speed [m/s])`` tuple, which a
caller turns into a ``gait.crawl.StepCommand`` or a ``quad_gait_msgs/StepCommand`` as it needs.
A stream draws each field independently from a table of values with a seeded generator, so the
same (table, count, seed) is the same stream in every process and on every machine.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

Command = tuple[float, float, float]
"""(length [m], height [m], speed [m/s]) of one step command."""

FIELDS = ("length", "height", "speed")
"""The order of a Command's fields, and the keys of a value table."""

COMMANDS: dict[str, Command] = {"default": (0.2, 0.05, 0.05), "solo12": (0.1, 0.03, 0.03)}
"""Per robot, its typical command (the demo's first): the one the latency benchmark repeats, the
plant and robustness benchmarks plan.  Steps of 1.0 s (default) and 0.83 s (Solo-12)."""

VARIED: dict[str, dict[str, tuple[float, ...]]] = {
    "default": {"length": (0.18, 0.2), "height": (0.04, 0.05, 0.06), "speed": (0.045, 0.05)},
    "solo12": {"length": (0.09, 0.1), "height": (0.025, 0.03, 0.035), "speed": (0.027, 0.03)},
}
"""Per robot, the values a varied command draws each field from [m, m, m/s]: every combination is
feasible, so that each solve of a varied stream starts from another command's answer."""

SOAK_MIX: dict[str, tuple[float, ...]] = {
    "length": (0.2,),
    "height": (0.04, 0.05, 0.06),
    "speed": (0.045, 0.05),
}
"""The soak's values per field [m, m, m/s] (default robot; steps of 1.0 and 1.11 s).  Every
combination chains feasibly after any other in a warm solve; a longer stride after a shorter one
(0.16 or 0.18 -> 0.2 m) or a faster step (0.055 m/s) sometimes costs the planner 10-20 s of
re-solving, which would measure the mix rather than the nodes."""


def draw_commands(values: Mapping[str, Sequence[float]], count: int, seed: int) -> list[Command]:
    """``count`` commands, each field drawn independently and uniformly from ``values[field]``
    with ``numpy.random.default_rng(seed)`` (fields drawn in FIELDS order, command after command).
    """
    rng = np.random.default_rng(seed)
    return [tuple(float(rng.choice(values[key])) for key in FIELDS) for _ in range(count)]


def varied_stream(robot: str, count: int, seed: int) -> list[Command]:
    """``count`` commands drawn from ``VARIED[robot]`` with ``seed``."""
    return draw_commands(VARIED[robot], count, seed)


CLASS_STEP_DURATIONS = (0.3, 0.45, 0.7, 1.0, 1.5, 2.2, 3.3, 5.0, 7.5, 9.0)
"""[s] one step per step-duration class (upper bounds 0.25 s x 1.5^k up to 10 s)."""
OUT_OF_RANGE_COMMANDS = (
    (-0.1, 0.05, 0.05),
    (0.2, math.nan, 0.05),
    (0.2, 0.05, 0.0),
    (1e9, 0.05, 0.05),
    (0.2, 0.05, math.inf),
)


def hostile_stream() -> list[tuple[str, Command]]:
    """A stream a fuzzer would send the planner: (kind, command) for every step-duration class
    (each builds its own NLP) a valid and an infeasible command (a long, high, fast stride: the
    speed search builds its NLP too), then out-of-range ones (negative, NaN, zero, huge)."""
    stream = []
    for duration in CLASS_STEP_DURATIONS:
        stream.append(("valid", (0.2, 0.05, 0.2 / (4 * duration))))
        stream.append(("infeasible", (0.4, 0.12, 0.4 / (4 * duration))))
    stream += [("out of range", command) for command in OUT_OF_RANGE_COMMANDS]
    return stream
