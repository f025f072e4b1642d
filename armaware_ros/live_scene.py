"""The server's scene: the scene file's obstacles plus those added and removed at run time."""

from __future__ import annotations

import threading

from armaware_ros.scene.scene import Obstacle, Scene


class LiveScene:
    """Thread-safe: topic callbacks edit it while service callbacks compose from it."""

    def __init__(self, base: Scene) -> None:
        self._base = base
        self._added: dict[str, Obstacle] = {}
        self._lock = threading.Lock()

    @property
    def name(self) -> str:
        return self._base.name

    def add(self, obstacle: Obstacle) -> bool:
        """Add or replace a run-time obstacle; returns True when it replaced one. File obstacles are fixed."""
        if any(o.id == obstacle.id for o in self._base.obstacles):
            raise ValueError(f"obstacle id '{obstacle.id}' belongs to the scene file '{self._base.name}'")
        with self._lock:
            replaced = obstacle.id in self._added
            self._added[obstacle.id] = obstacle
        return replaced

    def remove(self, obstacle_id: str) -> bool:
        with self._lock:
            return self._added.pop(obstacle_id, None) is not None

    def run_time_ids(self) -> list[str]:
        with self._lock:
            return sorted(self._added)

    def compose(self, extra: list[Obstacle] = ()) -> Scene:
        """The scene a request is served in: file + run-time + the request's own obstacles."""
        with self._lock:
            added = list(self._added.values())
        if not added and not extra:
            return self._base
        return Scene(list(self._base.obstacles) + added + list(extra), name=self._base.name,
                     support=self._base.support)
