"""A function that runs through torch.compile, or uncompiled where compiling fails."""

from __future__ import annotations

import logging

import torch

log = logging.getLogger(__name__)

# Inductor options for the constraint graphs, which are mostly 3-vectors, 3 x 3 matrices and
# joint vectors: inductor vectorizes them along those short innermost dimensions, where
# AVX-512's 16 floats (VectorizedN<double, 2> for doubles) leave most lanes masked off. With
# 256-bit vectors, paired in one process on this AVX-512 CPU (1000 candidates, compile_constraints):
# the terms graph UR5 1018 -> 1122 grasps/s, the clearance kernel as well 1112 -> 1145 (4 of 4
# rounds; its loops run along the spheres, so why it gains is not established); both together
# Panda 735 -> 793; the service's whole graph (40 candidates, 5 steps, one iteration) 46 -> 42 ms
# per sampling, median of 20 (docs/constraints.md). The eager samples stay bit for bit (the kernel is
# shared with them); the compiled ones kept their feasible counts in every round.
# Without AVX2 inductor falls back to scalar code.
SHORT_VECTORS = {"cpp.simdlen": 256}


class CompiledFunction:
    """`fn` through torch.compile(dynamic=True), compiled on the first call (tens of seconds on
    this CPU, cached on disk by torch). Where compiling fails (no C++ compiler, an operator
    inductor cannot lower) it warns once, naming `what`, and calls `eager` (default: `fn`
    itself) from then on. dynamic=None: torch's default (specialize on the first shapes,
    symbolic from the first recompilation). options: torch.compile's inductor options (e.g.
    SHORT_VECTORS)."""

    def __init__(self, fn, what: str, dynamic: bool | None = True, eager=None, options: dict | None = None):
        self.fn = fn
        self.what = what
        self.dynamic = dynamic
        self.options = options
        self.eager = fn if eager is None else eager
        self._compiled = None  # None (not yet), the compiled function, or False (compiling failed)

    @property
    def compiled(self) -> bool:
        return self._compiled not in (None, False)

    @property
    def failed(self) -> bool:
        """Compiling was tried and failed: calls run `eager`."""
        return self._compiled is False

    def __call__(self, *args, **kwargs):
        if torch.compiler.is_compiling():
            # Traced into an enclosing compiled function's graph. Initializing here would store
            # what dynamo makes of the nested torch.compile (the plain function), so every later
            # call from eager code would run uncompiled.
            return self.fn(*args, **kwargs)
        if self._compiled is None:
            # the first call traces and compiles: a long pause that would otherwise look like a hang
            log.info("compiling %s on its first call (tens of seconds on a 2-core CPU)", self.what)
            self._compiled = torch.compile(self.fn, dynamic=self.dynamic, options=self.options)
        if self._compiled is not False:
            try:
                return self._compiled(*args, **kwargs)
            except Exception as error:  # no C++ compiler, unsupported op
                log.warning("compiling %s failed (%s); using it uncompiled", self.what, error)
                self._compiled = False
        return self.eager(*args, **kwargs)
