"""Run one node on a multi-threaded executor until Ctrl-C, the way every executable here does."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node


def spin_node(make_node: Callable[[], Node], name: str, argv: list[str] | None, num_threads: int) -> int:
    """Exit code 1 with the reason when the node cannot start (missing or invalid files), else 0."""
    rclpy.init(args=argv)
    node = None
    try:
        try:
            node = make_node()
        except (FileNotFoundError, ValueError) as exc:
            print(f"{name}: cannot start: {exc}", file=sys.stderr)
            return 1
        executor = MultiThreadedExecutor(num_threads=num_threads)
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
