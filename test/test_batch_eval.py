"""batch_eval.BatchFunction against the same CasADi function called the ordinary way."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from quad_gait_planner.planning.batch_eval import MIN_CHUNK, BatchFunction


def _function() -> ca.Function:
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2)
    return ca.Function("f", [x, y], [ca.sin(x) * y[0], ca.vertcat(ca.dot(x, x), y[1] ** 3)])


def test_matches_the_ordinary_call_for_every_sample_count() -> None:
    function, rng = _function(), np.random.default_rng(0)
    batch = BatchFunction(function, cache_size=2)
    for count in (1, 7, 400, 7, 33, 1):  # reuses and evicts the cached buffers
        x, y = rng.normal(size=(3, count)), rng.normal(size=(2, count))
        expected = [np.array(out) for out in function(x, y)]
        got = batch(x, y)
        assert len(got) == 2
        for e, g in zip(expected, got):
            assert g.shape == (e.shape[0], count)
            np.testing.assert_allclose(g, e.reshape(e.shape[0], count), rtol=0, atol=1e-15)


def test_results_are_not_overwritten_by_the_next_call() -> None:
    batch = BatchFunction(_function())
    first = batch(np.ones((3, 5)), np.ones((2, 5)))[0]
    kept = first.copy()
    batch(np.zeros((3, 5)), np.zeros((2, 5)))
    np.testing.assert_array_equal(first, kept)


def test_wrong_inputs_are_rejected_naming_the_input() -> None:
    batch = BatchFunction(_function())
    with pytest.raises(ValueError, match="expected 2 inputs"):
        batch(np.ones((3, 4)))
    with pytest.raises(ValueError, match="input 1 has shape"):
        batch(np.ones((3, 4)), np.ones((3, 4)))
    matrix = ca.SX.sym("m", 2, 2)
    with pytest.raises(ValueError, match="input 0 must be a dense column"):
        BatchFunction(ca.Function("g", [matrix], [matrix[0, 0]]))


def test_a_batch_split_over_threads_equals_the_ordinary_call() -> None:
    function, rng = _function(), np.random.default_rng(1)
    split = BatchFunction(function, chunks=3)
    for count in (
        1,
        2 * MIN_CHUNK - 1,
        2 * MIN_CHUNK,
        3 * MIN_CHUNK + 5,
    ):  # some too small to split
        x, y = rng.normal(size=(3, count)), rng.normal(size=(2, count))
        expected = [np.array(out).reshape(-1, count) for out in function(x, y)]
        for e, g in zip(expected, split(x, y)):
            np.testing.assert_array_equal(g, e)
    assert {chunk for chunk, _ in split._buffers} == {0, 1, 2}  # the large batches were split


def test_buffers_of_chunks_over_max_kept_samples_are_not_kept() -> None:
    function, rng = _function(), np.random.default_rng(2)
    bounded = BatchFunction(function, chunks=1, max_kept_samples=50)
    for count in (50, 51, 400, 50):
        x, y = rng.normal(size=(3, count)), rng.normal(size=(2, count))
        expected = [np.array(out).reshape(-1, count) for out in function(x, y)]
        for e, g in zip(expected, bounded(x, y)):
            np.testing.assert_array_equal(g, e)
    assert list(bounded._buffers) == [(0, 50)] and bounded.unkept == 2
