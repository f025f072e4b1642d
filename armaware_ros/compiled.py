"""A function that runs through torch.compile, or uncompiled where compiling fails."""

from __future__ import annotations

import logging

import torch

log = logging.getLogger(__name__)


class CompiledFunction:
    """`fn` through torch.compile(dynamic=True), compiled on the first call (tens of seconds on
    this CPU, cached on disk by torch). Where compiling fails (no C++ compiler, an operator
    inductor cannot lower) it warns once, naming `what`, and calls `fn` itself from then on."""

    def __init__(self, fn, what: str):
        self.fn = fn
        self.what = what
        self._compiled = None  # None (not yet), the compiled function, or False (compiling failed)

    @property
    def compiled(self) -> bool:
        return self._compiled not in (None, False)

    def __call__(self, *args, **kwargs):
        if self._compiled is None:
            self._compiled = torch.compile(self.fn, dynamic=True)
        if self._compiled is not False:
            try:
                return self._compiled(*args, **kwargs)
            except Exception as error:  # no C++ compiler, unsupported op
                log.warning("compiling %s failed (%s); using it uncompiled", self.what, error)
                self._compiled = False
        return self.fn(*args, **kwargs)
