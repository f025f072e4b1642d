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

    def __post_init__(self):
        # Runs of consecutive spheres on one frame (a sphere file lists each link's spheres
        # together): world_centres transforms each run by its frame's slice of the FK instead
        # of gathering a frame per sphere, the same numbers at half the time (the Allegro's 96
        # spheres on 21 frames for 1000 hands, compiled: 2.1 -> 1.0 ms; one-off, docs/constraints.md).
        frame = self.frame.tolist()
        starts = [i for i in range(len(frame)) if i == 0 or frame[i] != frame[i - 1]]
        self._runs = [(frame[a], a, b) for a, b in zip(starts, starts[1:] + [len(frame)], strict=True)]

    def world_centres(self, fk: FkResult, fusible: bool = False) -> torch.Tensor:
        """(..., S, 3) sphere centres in the tree's root frame (fusible: see KinematicTree.forward)."""
        centre = self.centre.to(fk.R)
        parts = [rotate(fk.R[..., f, None, :, :], centre[a:b], fusible) + fk.p[..., f, None, :]
                 for f, a, b in self._runs]
        return torch.cat(parts, dim=-2) if parts else fk.p[..., :0, :]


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
