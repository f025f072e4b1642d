"""Where grasp_server's default parameter file lives (source tree or installed share/)."""

from __future__ import annotations

from armaware_ros.kinematics.config_paths import config_dir


def default_params_file():
    path = config_dir() / "grasp_server.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"grasp_server parameter file does not exist: {path}")
    return path
