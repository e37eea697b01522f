"""Evaluate a CasADi function at many samples at once, directly on numpy arrays.

Calling a CasADi Function with numpy arguments converts every number to and from a DM, at about
70 ns each: for the 4,000 samples of a 4 s cycle's key points that is more than the compiled
code itself takes.  A FunctionBuffer (CasADi >= 3.7) evaluates on caller-owned memory instead,
so here the function is mapped over the sample count and evaluated through one, with one
sample per column of every input and output.

A FunctionBuffer evaluates without holding Python's GIL, so a large batch is split into
``chunks`` parts evaluated at once on as many threads: the 1 kHz re-check of a 4 s cycle
(4,001 samples) then uses a free second core, and costs no more than one thread when that core
is busy.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np

MIN_CHUNK = 1000
"""Samples per chunk below which a batch is not split: a thread's hand-over costs about as much
as several hundred samples, so smaller batches gain nothing from a split."""
DEFAULT_CHUNKS = min(2, os.cpu_count() or 1)

_pool: ThreadPoolExecutor | None = None


def _helper_pool() -> ThreadPoolExecutor:
    """The threads that evaluate every chunk but the first (shared by all batch functions)."""
    global _pool
    if _pool is None:
        _pool = ThreadPoolExecutor(
            max_workers=max(1, DEFAULT_CHUNKS - 1), thread_name_prefix="batch-eval"
        )
    return _pool


class _MappedBuffers:
    """``function`` mapped over ``count`` samples with column-major numpy arrays bound as its
    inputs and outputs."""

    def __init__(self, function: ca.Function, count: int):
        mapped = function.map(count)
        self.buffer, self.evaluate = mapped.buffer()
        self.inputs = [np.zeros(mapped.size_in(k), order="F") for k in range(mapped.n_in())]
        self.outputs = [np.zeros(mapped.size_out(k), order="F") for k in range(mapped.n_out())]
        # reshape(-1, order="F") of a Fortran array is a view: the bound memory is the array's.
        for k, array in enumerate(self.inputs):
            self.buffer.set_arg(k, memoryview(array.reshape(-1, order="F")))
        for k, array in enumerate(self.outputs):
            self.buffer.set_res(k, memoryview(array.reshape(-1, order="F")))

    def run(self) -> None:
        self.evaluate()
        if self.buffer.ret() != 0:
            raise RuntimeError(f"evaluation failed (return code {self.buffer.ret()})")


class BatchFunction:
    """``function`` (dense inputs and outputs, one column each) evaluated on arrays of samples:
    call it with one (rows x N) array per input and get one (rows x N) array per output.

    Mapped buffers are kept for the most recent ``cache_size`` (chunk, sample count) pairs, and
    only for chunks of at most ``max_kept_samples`` samples (None: any); a larger chunk's buffers
    are released after its call (memory stays bounded however long the inputs).  Not
    thread-safe: the buffers are shared by calls.
    """

    def __init__(
        self,
        function: ca.Function,
        cache_size: int = 16,
        chunks: int | None = None,
        max_kept_samples: int | None = None,
    ):
        for k in range(function.n_in()):
            if function.size2_in(k) != 1 or not function.sparsity_in(k).is_dense():
                raise ValueError(f"{function.name()}: input {k} must be a dense column")
        for k in range(function.n_out()):
            if function.size2_out(k) != 1 or not function.sparsity_out(k).is_dense():
                raise ValueError(f"{function.name()}: output {k} must be a dense column")
        chunks = DEFAULT_CHUNKS if chunks is None else chunks
        if chunks < 1:
            raise ValueError(f"chunks: must be at least 1, got {chunks}")
        self.function, self.cache_size, self.chunks = function, cache_size, chunks
        self.max_kept_samples = max_kept_samples
        self.unkept = 0  # buffers made for one call only (chunks over max_kept_samples)
        self._buffers: OrderedDict[tuple[int, int], _MappedBuffers] = OrderedDict()

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        if len(inputs) != self.function.n_in():
            raise ValueError(
                f"{self.function.name()}: expected {self.function.n_in()} inputs, "
                f"got {len(inputs)}"
            )
        count = np.shape(inputs[0])[1]
        for k, value in enumerate(inputs):
            if np.shape(value) != (self.function.size1_in(k), count):
                raise ValueError(
                    f"{self.function.name()}: input {k} has shape {np.shape(value)}, "
                    f"expected {(self.function.size1_in(k), count)}"
                )
        chunks = max(1, min(self.chunks, count // MIN_CHUNK))
        bounds = np.linspace(0, count, chunks + 1).astype(int)
        parts = []
        for chunk, (start, stop) in enumerate(zip(bounds[:-1], bounds[1:])):
            buffers = self._buffers_for(chunk, int(stop - start))
            for target, value in zip(buffers.inputs, inputs):
                target[...] = value[:, start:stop]
            parts.append(buffers)
        helpers = [_helper_pool().submit(part.run) for part in parts[1:]]
        failures = []
        for run in [parts[0].run] + [helper.result for helper in helpers]:
            try:
                run()
            except RuntimeError as error:  # wait for every chunk before reporting one
                failures.append(error)
        if failures:
            raise RuntimeError(f"{self.function.name()}: {failures[0]}")
        if chunks == 1:
            return [output.copy() for output in parts[0].outputs]
        return [
            np.hstack([part.outputs[k] for part in parts]) for k in range(self.function.n_out())
        ]

    def _buffers_for(self, chunk: int, count: int) -> _MappedBuffers:
        if self.max_kept_samples is not None and count > self.max_kept_samples:
            self.unkept += 1
            return _MappedBuffers(self.function, count)  # freed with this call's parts
        key = (chunk, count)
        if key in self._buffers:
            self._buffers.move_to_end(key)
        else:
            self._buffers[key] = _MappedBuffers(self.function, count)
            if len(self._buffers) > self.cache_size:
                self._buffers.popitem(last=False)
        return self._buffers[key]
