"""What machine a figure was measured on, for the benchmark's and the throughput's JSON.

Two machines of this project's pool have given different figures from the same code, seeds and
objects: one with AVX-512, one with AVX2 only. torch picks its CPU kernels by the vector ISA, so
float rounding differs between them, and a few sampled grasps and execution checks go the other
way (docs/results.md, "Machines"); throughput differs by about a third. So every figure
records the machine, and a benchmark whose per-object results come from more than one says so.
"""

from __future__ import annotations

import functools
import os
import platform
from importlib import metadata


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def machine_description() -> dict:
    """CPU model, logical cores, the vector ISA torch dispatches to, and the versions that decide
    the figures' rounding (torch, numpy, mujoco). Read once per process (a benchmark tags every
    per-object result with it)."""
    return dict(_description())


@functools.cache
def _description() -> dict:
    import torch

    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "vector_isa": torch.backends.cpu.get_cpu_capability(),
        "torch": torch.__version__,
        "numpy": _version("numpy"),
        "mujoco": _version("mujoco"),
    }


def machine_tag(description: dict | None = None) -> str:
    """One line for a per-object result: 'AMD EPYC, AVX2, 2 cores'."""
    d = description or machine_description()
    return f"{d['cpu']}, {d['vector_isa']}, {d['cores']} cores"


def machines_text(machines: dict[str, int] | None) -> str | None:
    """A benchmark's `machines` ({tag: object-method results}) in words: the tag, or each tag with
    its count where a resumed run mixed them; None where unrecorded."""
    if not machines:
        return None
    if len(machines) == 1:
        return next(iter(machines))
    return "; ".join(f"{tag} ({n} object-method results)" for tag, n in machines.items())
