"""Sanity checks on object point clouds before any sampling work is spent on them."""

from __future__ import annotations

import numpy as np

MIN_POINTS = 32
DEFAULT_MAX_POINTS = 1_000_000


class CloudError(ValueError):
    """The object point cloud is unusable; the message says why."""


def check_object_cloud(points: np.ndarray, max_points: int = DEFAULT_MAX_POINTS,
                       raw_count: int | None = None) -> np.ndarray:
    """Validate an (N, 3) cloud that already had its non-finite points removed.

    `raw_count` is the number of points before NaN removal, to tell "empty" from "all NaN".
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise CloudError(f"cloud must have shape (N, 3), got {points.shape}")
    n_raw = points.shape[0] if raw_count is None else raw_count
    if n_raw == 0:
        raise CloudError("cloud is empty")
    if n_raw > max_points:
        raise CloudError(f"cloud has {n_raw} points, above the limit of {max_points}")
    if not np.isfinite(points).all():
        raise CloudError("cloud has NaN or inf coordinates")
    if points.shape[0] < MIN_POINTS:
        dropped = n_raw - points.shape[0]
        extra = f" after dropping {dropped} NaN/inf points" if dropped else ""
        raise CloudError(f"cloud has {points.shape[0]} valid points{extra}; at least {MIN_POINTS} are needed")
    if float(np.ptp(points, axis=0).max()) < 1e-6:
        raise CloudError("all cloud points are identical; no object shape to grasp")
    return points
