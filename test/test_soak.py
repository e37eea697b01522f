"""A shortened soak (``quad_gait_planner.ros.soak``, the engine of bench/soak.py): 60 consecutive
step commands through the running planner and plant nodes, every one answered, planned and
executed, and neither node's memory growing.

The full 1,000-command soak is run by hand (docs/soak.md); at 60 commands (about 45 s) the growth
bound is the full soak's target, 20 MB, which a leak of 0.4 MB or more per command after the
warm-up still breaks.  The mix is seeded and the solves deterministic, so the planner's one-time
step (its speed-search NLP, built the first time a solve stalls) either happens in every run or
in none.
"""

from __future__ import annotations

import numpy as np
import pytest

from quad_gait_planner.ros.soak import GROWTH_TARGET, NODES, run_soak
from ros_harness import domain_id

pytestmark = [pytest.mark.ros, pytest.mark.slow]  # slow: 60 commands, about 45 s

COMMANDS = 60
CACHE_STEP_LIMIT = 60.0
"""[MB] the largest single rise of a node's RSS: one NLP built into the planner's cache."""


def test_a_short_soak_loses_nothing_and_does_not_grow():
    result = run_soak(COMMANDS, seed=1, progress=None, domain=domain_id(53))
    assert len(result.outcome) == COMMANDS
    assert result.lost == 0, [
        k for k, outcome in enumerate(result.outcome) if outcome != "executed"
    ]
    assert result.count("executed") == COMMANDS, sorted(set(result.outcome))
    done = np.array(result.done)
    assert done[:, :3].sum() == 0, "no tip, slip or fall"
    assert done[:, 4].sum() == pytest.approx(0.2 * COMMANDS, rel=0.01), "0.2 m walked per command"
    assert result.unscheduled == 0, "every trajectory ran against its gait_plan"
    for name in NODES:
        assert len(result.rss[name]) == COMMANDS
        step, after = result.largest_step(name)
        # A leak climbs steadily; the planner's NLP cache (at most 3 NLPs) fills in a step, when a
        # command needs an NLP of another class (a speed search's: 36 MB measured).
        assert result.growth(name) - max(step, 0.0) <= GROWTH_TARGET, (
            f"{name}: RSS grew {result.growth(name):.1f} MB after the warm-up besides its "
            f"largest rise, {step:.1f} MB after command {after}: a leak (docs/soak.md): "
            f"{result.rss[name]}"
        )
        assert step <= CACHE_STEP_LIMIT, (name, step, after)
    assert np.isfinite(result.latency).all()
