"""A function that runs through torch.compile, or uncompiled where compiling fails."""

from __future__ import annotations

import logging

import torch

log = logging.getLogger(__name__)


class CompiledFunction:
    """`fn` through torch.compile(dynamic=True), compiled on the first call (tens of seconds on
    this CPU, cached on disk by torch). Where compiling fails (no C++ compiler, an operator
    inductor cannot lower) it warns once, naming `what`, and calls `eager` (default: `fn`
    itself) from then on. dynamic=None: torch's default (specialize on the first shapes,
    symbolic from the first recompilation)."""

    def __init__(self, fn, what: str, dynamic: bool | None = True, eager=None):
        self.fn = fn
        self.what = what
        self.dynamic = dynamic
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
            self._compiled = torch.compile(self.fn, dynamic=self.dynamic)
        if self._compiled is not False:
            try:
                return self._compiled(*args, **kwargs)
            except Exception as error:  # no C++ compiler, unsupported op
                log.warning("compiling %s failed (%s); using it uncompiled", self.what, error)
                self._compiled = False
        return self.eager(*args, **kwargs)
