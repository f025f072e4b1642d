"""Sphere collision models: spheres rigidly attached to the frames of a kinematic tree.

YAML layout (written by armaware_ros.kinematics.sphere_fit):
    urdf: <asset spec>
    links:
      <link name>:
        - [x, y, z, radius]      # centre in the link frame, metres
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
import yaml

from armaware_ros.kinematics.tree import FkResult, rotate


@dataclass
class SphereModel:
    frame: torch.Tensor  # (S,) long: frame index in the tree the spheres were bound to
    centre: torch.Tensor  # (S, 3) in the frame
    radius: torch.Tensor  # (S,)
    link_names: list[str]  # (S,) link of each sphere, for reports

    def __len__(self) -> int:
        return int(self.radius.shape[0])

    def world_centres(self, fk: FkResult, fusible: bool = False) -> torch.Tensor:
        """(..., S, 3) sphere centres in the tree's root frame (fusible: see KinematicTree.forward)."""
        R = fk.R[..., self.frame, :, :]
        p = fk.p[..., self.frame, :]
        return rotate(R, self.centre.to(R), fusible) + p


def read_sphere_yaml(path: Path) -> dict[str, list[list[float]]]:
    if not path.is_file():
        raise FileNotFoundError(f"sphere file does not exist: {path} (generate it with "
                                "python -m armaware_ros.kinematics.sphere_fit)")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict) or not isinstance(data.get("links"), dict):
        raise ValueError(f"sphere file {path}: expected a mapping with a 'links' mapping")
    for link, spheres in data["links"].items():
        if not isinstance(spheres, list) or any(not isinstance(s, list) or len(s) != 4 for s in spheres):
            raise ValueError(f"sphere file {path}: link '{link}' must list [x, y, z, radius] entries")
    return data["links"]


def bind_spheres(links: dict[str, list[list[float]]], frame_names: list[str], source: str = "") -> SphereModel:
    frames, centres, radii, names = [], [], [], []
    for link, spheres in links.items():
        if link not in frame_names:
            raise ValueError(f"sphere file {source}: link '{link}' is not a frame of the chain {frame_names}")
        for x, y, z, r in spheres:
            frames.append(frame_names.index(link))
            centres.append([x, y, z])
            radii.append(r)
            names.append(link)
    return SphereModel(
        frame=torch.tensor(frames, dtype=torch.long),
        centre=torch.tensor(centres, dtype=torch.float64).reshape(-1, 3),
        radius=torch.tensor(radii, dtype=torch.float64),
        link_names=names,
    )


def load_sphere_model(path: Path, frame_names: list[str]) -> SphereModel:
    return bind_spheres(read_sphere_yaml(path), frame_names, str(path))
