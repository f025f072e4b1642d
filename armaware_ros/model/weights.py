"""Saving and loading the shipped grasp-model weights (one file: config + state dict).

File format (torch.save of a plain dict, loadable with weights_only=True):
    {"format": "armaware_grasp_model", "format_version": 1,
     "config": GraspModelConfig.to_dict(), "state_dict": {...}, "metadata": {...}}
The metadata (dataset version, hand, training command, metrics) is also written beside the
weights as JSON by the training entry point, for people to read.
"""

from __future__ import annotations

import os
import sys
import zipfile
from pathlib import Path

import torch

from armaware_ros.model.grasp_model import GraspModel, GraspModelConfig

FORMAT = "armaware_grasp_model"
FORMAT_VERSION = 1
DEFAULT_WEIGHTS_NAME = "grasp_model.pt"
ENV_VAR = "ARMAWARE_GRASP_MODEL"


class GraspModelWeightsError(ValueError):
    """The weights file exists but cannot be used; the message names the file and why."""


def default_weights_path() -> Path:
    """$ARMAWARE_GRASP_MODEL, else models/grasp_model.pt of the source tree, else the install share."""
    if os.environ.get(ENV_VAR):
        return Path(os.environ[ENV_VAR])
    source = Path(__file__).resolve().parents[2] / "models" / DEFAULT_WEIGHTS_NAME
    if source.exists():
        return source
    installed = Path(sys.prefix) / "share" / "armaware_ros" / "models" / DEFAULT_WEIGHTS_NAME
    return installed if installed.exists() else source


def weights_label(path: str | Path) -> str:
    """How reports name a weights file: relative to the source tree when inside it (the same
    label on every checkout), else the absolute path."""
    path, root = Path(path).resolve(), Path(__file__).resolve().parents[2]
    return str(path.relative_to(root)) if path.is_relative_to(root) else str(path)


def save_grasp_model(model: GraspModel, path: str | Path, metadata: dict | None = None) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "config": model.config.to_dict(),
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
        "metadata": metadata or {},
    }
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(blob, tmp)
    tmp.replace(path)
    return path


def load_grasp_model(path: str | Path | None = None, map_location: str = "cpu") -> GraspModel:
    """Load the grasp model (eval mode). Its metadata dict is at `model.metadata`.

    Raises FileNotFoundError if the file is missing and GraspModelWeightsError if it is not
    a readable grasp-model file (truncated, wrong format, mismatched tensors); both name it.
    """
    path = Path(path) if path is not None else default_weights_path()
    if not path.is_file():
        raise FileNotFoundError(
            f"grasp-model weights file not found: {path} (train one with "
            f"`python -m armaware_ros.model.train --config config/training/grasp_model.yaml` "
            f"or set ${ENV_VAR})"
        )
    try:
        blob = torch.load(path, map_location=map_location, weights_only=True)
    except (RuntimeError, EOFError, OSError, zipfile.BadZipFile, ValueError) as exc:
        raise GraspModelWeightsError(
            f"grasp-model weights file {path} is corrupt or not a torch file: {exc}"
        ) from exc
    except Exception as exc:  # unpickling errors of weights_only loads have varied types
        raise GraspModelWeightsError(
            f"grasp-model weights file {path} is corrupt (cannot be unpickled: {exc})"
        ) from exc
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise GraspModelWeightsError(
            f"{path} is not a grasp-model weights file (missing format tag '{FORMAT}')"
        )
    if blob.get("format_version") != FORMAT_VERSION:
        raise GraspModelWeightsError(
            f"{path} has format version {blob.get('format_version')}, this code reads {FORMAT_VERSION}"
        )
    try:
        config = GraspModelConfig.from_dict(blob["config"])
        model = GraspModel(config)
        model.load_state_dict(blob["state_dict"], strict=True)
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise GraspModelWeightsError(f"{path} does not match the grasp-model architecture: {exc}") from exc
    for name, tensor in model.state_dict().items():
        if tensor.is_floating_point() and not torch.isfinite(tensor).all():
            raise GraspModelWeightsError(f"{path} holds non-finite values in '{name}'")
    model.metadata = dict(blob.get("metadata") or {})
    model.weights_path = path
    return model.eval()
