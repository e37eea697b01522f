"""Evaluate a CasADi function at many samples at once, directly on numpy arrays.

Calling a CasADi Function with numpy arguments converts every number to and from a DM, at about
70 ns each: for the 4,000 samples of a 4 s cycle's key points that is more than the compiled
code itself takes.  A FunctionBuffer (CasADi >= 3.7) evaluates on caller-owned memory instead,
so here the function is mapped over the sample count and evaluated through one, with one
sample per column of every input and output.
"""
from __future__ import annotations

from collections import OrderedDict

import casadi as ca
import numpy as np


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


class BatchFunction:
    """``function`` (dense inputs and outputs, one column each) evaluated on arrays of samples:
    call it with one (rows x N) array per input and get one (rows x N) array per output.

    Mapped buffers are kept for the most recent ``cache_size`` sample counts.  Not thread-safe:
    the buffers are shared by calls.
    """

    def __init__(self, function: ca.Function, cache_size: int = 8):
        for k in range(function.n_in()):
            if function.size2_in(k) != 1 or not function.sparsity_in(k).is_dense():
                raise ValueError(f"{function.name()}: input {k} must be a dense column")
        for k in range(function.n_out()):
            if function.size2_out(k) != 1 or not function.sparsity_out(k).is_dense():
                raise ValueError(f"{function.name()}: output {k} must be a dense column")
        self.function, self.cache_size = function, cache_size
        self._buffers: OrderedDict[int, _MappedBuffers] = OrderedDict()

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        if len(inputs) != self.function.n_in():
            raise ValueError(f"{self.function.name()}: expected {self.function.n_in()} inputs, got {len(inputs)}")
        count = np.shape(inputs[0])[1]
        buffers = self._buffers_for(count)
        for k, (target, value) in enumerate(zip(buffers.inputs, inputs)):
            if np.shape(value) != target.shape:
                raise ValueError(f"{self.function.name()}: input {k} has shape {np.shape(value)}, "
                                 f"expected {target.shape}")
            target[...] = value
        buffers.evaluate()
        if buffers.buffer.ret() != 0:
            raise RuntimeError(f"{self.function.name()}: evaluation failed (return code {buffers.buffer.ret()})")
        return [output.copy() for output in buffers.outputs]

    def _buffers_for(self, count: int) -> _MappedBuffers:
        if count in self._buffers:
            self._buffers.move_to_end(count)
        else:
            self._buffers[count] = _MappedBuffers(self.function, count)
            if len(self._buffers) > self.cache_size:
                self._buffers.popitem(last=False)
        return self._buffers[count]
