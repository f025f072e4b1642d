"""Where the YAML configuration lives: the source tree's config/, or share/ when installed."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import yaml


def config_dir() -> Path:
    """$ARMAWARE_CONFIG_DIR, else <repo>/config, else <prefix>/share/armaware_ros/config."""
    env = os.environ.get("ARMAWARE_CONFIG_DIR")
    if env:
        return Path(env)
    source_tree = Path(__file__).resolve().parents[2] / "config"
    if source_tree.is_dir():
        return source_tree
    return Path(sys.prefix) / "share" / "armaware_ros" / "config"


def find_config(kind: str, name_or_path: str | Path) -> Path:
    """A named config (`ur5` -> config/<kind>/ur5.yaml) or an explicit YAML path."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or os.sep in text:
        path = Path(text)
        if not path.is_file():
            raise FileNotFoundError(f"{kind} config file does not exist: {path}")
        return path
    folder = config_dir() / kind
    path = folder / f"{text}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.yaml") if not p.stem.endswith("_spheres"))
        raise ValueError(f"unknown {kind[:-1] if kind.endswith('s') else kind} '{text}'; known: {known}")
    return path


def load_config_mapping(kind: str, name_or_path: str | Path, what: str) -> tuple[Path, dict]:
    """Find a config (see find_config) and read it as a YAML mapping; `what` names it in errors.

    `extends: <name>` takes the named config of the same kind (config/<kind>/<name>.yaml) and
    replaces its top-level entries by this file's: `extends: ur5` with an `ik:` entry is the UR5
    with another IK solver. Relative paths (sphere files) resolve against the returned path, this
    file's: keep an extending file beside its base in config/<kind>/."""
    path = find_config(kind, name_or_path)
    data = _read_mapping(path, what)
    seen = [path.resolve()]
    while "extends" in data:
        base = data.pop("extends")
        base_path = find_config(kind, str(base)) if isinstance(base, str) and base else None
        if base_path is None or base_path.resolve() in seen:
            raise ValueError(f"{what} {seen[-1]}: 'extends' must name another {kind} config, got {base!r}")
        seen.append(base_path.resolve())
        data = {**_read_mapping(base_path, what), **data}
    return path, data


def _read_mapping(path: Path, what: str) -> dict:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{what} {path} is not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{what} {path}: expected a mapping at the top level")
    return data
