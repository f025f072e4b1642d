"""armaware_ros.allocator: glibc keeps freed tensor memory, so large tensors stop faulting pages in.

Each case runs in a fresh interpreter: the settings are process-wide and the heap's history counts.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

# Runs the noise predictor's forward pass on 8000 rows, as the start noise choice does (8 MB
# activations), and prints the minor page faults of 10 calls after 5 that warm up.
_PROBE = """
import json, resource, sys
from armaware_ros.allocator import keep_freed_memory
took = keep_freed_memory() if sys.argv[1] == "keep" else None
import torch
from armaware_ros.model.denoiser import NoisePredictor
torch.manual_seed(0)
net = NoisePredictor(feature_dim=256, hidden=256, blocks=2)
x, feature = torch.randn(8000, 9), torch.randn(1, 256)
def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
with torch.inference_mode():
    for _ in range(5):
        net(x, 500, feature)
    start = faults()
    for _ in range(10):
        net(x, 500, feature)
print(json.dumps({"took": took, "faults": faults() - start}))
"""


def _probe(mode: str, **env) -> dict:
    environment = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    out = subprocess.run([sys.executable, "-c", _PROBE, mode], env={**environment, **env}, capture_output=True,
                         text=True, check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_keeping_freed_memory_stops_the_page_faults_of_large_tensors():
    default, kept = _probe("default"), _probe("keep")
    assert kept["took"] is True
    # glibc's default maps thousands of the activations' pages afresh at every call
    assert default["faults"] > 30_000, default
    # kept: none at most calls; glibc still moves the heap now and then (0-6,000 in 10 calls here)
    assert kept["faults"] < default["faults"] / 5, (kept, default)


def test_the_users_own_malloc_settings_are_left_alone():
    assert _probe("keep", MALLOC_TRIM_THRESHOLD_="131072")["took"] is False
