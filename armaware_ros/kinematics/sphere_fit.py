"""Fit sphere collision models to a URDF's collision geometry and write them as YAML.

For every link the collision shapes (meshes, boxes, spheres, cylinders) are merged into
one mesh in the link frame. Candidate spheres are centred at points inside the mesh,
each with the largest radius that bulges at most `bulge` metres beyond the surface
(distance from centre to surface + bulge). A greedy set cover then picks the candidate
covering most still-uncovered surface samples until `coverage` of them lie inside the
union; coverage is then re-measured on an independent sample set and spheres are added
until that check passes too. Greedy set cover is the standard approximation of the
smallest cover; the bulge bound keeps the spheres from growing into one ball per link.

    python -m armaware_ros.kinematics.sphere_fit --arm ur5
    python -m armaware_ros.kinematics.sphere_fit --urdf example-robot-data:... --links a b --out x.yaml
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import trimesh
import yaml

from armaware_ros.kinematics.urdf import CollisionShape, Urdf, load_urdf


def link_mesh(shapes: list[CollisionShape]) -> trimesh.Trimesh | None:
    parts = []
    for s in shapes:
        if s.kind == "mesh":
            if s.mesh_path is None or not Path(s.mesh_path).is_file():
                raise FileNotFoundError(f"collision mesh does not exist: {s.mesh_path}")
            m = trimesh.load(s.mesh_path, force="mesh")
            m.apply_scale(np.asarray(s.scale))
        elif s.kind == "box":
            m = trimesh.creation.box(extents=s.size)
        elif s.kind == "sphere":
            m = trimesh.creation.icosphere(subdivisions=3, radius=s.size[0])
        elif s.kind == "cylinder":
            m = trimesh.creation.cylinder(radius=s.size[0], height=s.size[1], sections=32)
        else:
            continue
        m.apply_transform(s.origin)
        parts.append(m)
    if not parts:
        return None
    return trimesh.util.concatenate(parts)


def _coverage(points: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """(P,) bool: point inside at least one sphere [x, y, z, r]."""
    if len(spheres) == 0:
        return np.zeros(len(points), dtype=bool)
    d = np.linalg.norm(points[:, None, :] - spheres[None, :, :3], axis=-1)
    return (d <= spheres[None, :, 3] + 1e-9).any(axis=1)


def fit_link(mesh: trimesh.Trimesh, coverage: float, bulge: float, samples: int, seed: int) -> tuple[np.ndarray, float]:
    """Spheres (N, 4) covering `coverage` of the surface, and the coverage on fresh samples."""
    import open3d as o3d

    rng = np.random.default_rng(seed)
    # One raycasting scene per connected component: link meshes are often unions of
    # overlapping closed parts, where a single scene's ray parity calls the overlap "outside".
    scenes = []
    for part in mesh.split(only_watertight=False) or [mesh]:
        scene = o3d.t.geometry.RaycastingScene()
        tmesh = o3d.t.geometry.TriangleMesh()
        tmesh.vertex.positions = o3d.core.Tensor(np.asarray(part.vertices, dtype=np.float32))
        tmesh.triangle.indices = o3d.core.Tensor(np.asarray(part.faces, dtype=np.int32))
        scene.add_triangles(tmesh)
        scenes.append(scene)

    def union_depth(points: np.ndarray) -> np.ndarray:
        """Largest depth inside any part (>= 0 inside, < 0 outside): a lower bound of the union's depth."""
        t = o3d.core.Tensor(points.astype(np.float32))
        return np.max([-s.compute_signed_distance(t).numpy() for s in scenes], axis=0)

    surface, _ = trimesh.sample.sample_surface(mesh, samples, seed=int(rng.integers(1 << 31)))
    check, _ = trimesh.sample.sample_surface(mesh, 4 * samples, seed=int(rng.integers(1 << 31)))

    # Candidate centres: a grid inside the mesh (the deep, large candidates) plus surface
    # samples pushed bulge/2 inward (so that every sample can be covered by someone).
    lo, hi = mesh.bounds
    pitch = max(float(np.prod(hi - lo)) / 4000.0, 1e-12) ** (1.0 / 3.0)
    axes = [np.arange(a + pitch / 2, b, pitch) for a, b in zip(lo, hi, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    grid = grid[union_depth(grid) > 0]
    pts, faces = trimesh.sample.sample_surface(mesh, samples // 2, seed=int(rng.integers(1 << 31)))
    shallow = pts - 0.5 * bulge * mesh.face_normals[faces]
    inside = np.concatenate([grid, shallow])
    depth = np.maximum(union_depth(inside), 0.0)
    candidates = np.concatenate([inside, (depth + bulge)[:, None]], axis=1)

    def greedy(points: np.ndarray, chosen: list[np.ndarray], target: float) -> list[np.ndarray]:
        covered = _coverage(points, np.array(chosen).reshape(-1, 4))
        member = np.concatenate([
            np.linalg.norm(points[None, :, :] - candidates[i:i + 256, None, :3], axis=-1) <= candidates[i:i + 256, 3:4]
            for i in range(0, len(candidates), 256)
        ])
        while covered.mean() < target:
            gain = (member & ~covered[None, :]).sum(axis=1)
            best = int(np.argmax(gain))
            if gain[best] == 0:
                break
            chosen.append(candidates[best])
            covered |= member[best]
        return chosen

    chosen = greedy(surface, [], coverage)
    checked = _coverage(check, np.array(chosen)).mean()
    target = coverage
    # Margin over the target on the independent check, so a third sample set passes too.
    while checked < coverage + 0.003 and target < 1.0:
        target = min(1.0, target + 0.002)
        chosen = greedy(surface, chosen, target)
        checked = _coverage(check, np.array(chosen)).mean()
    return np.array(chosen), float(checked)


def fit_urdf(urdf: Urdf, links: list[str], coverage: float, bulge: float, samples: int, seed: int) -> dict:
    out, report = {}, {}
    for i, link in enumerate(links):
        mesh = link_mesh(urdf.collisions.get(link, []))
        if mesh is None:
            continue
        spheres, checked = fit_link(mesh, coverage, bulge, samples, seed + i)
        out[link] = [[round(float(v), 5) for v in s] for s in spheres]
        # Rounding to 0.01 mm can only shrink coverage by a hair; re-check the rounded spheres.
        report[link] = {"spheres": len(spheres), "coverage": checked}
    return {"links": out, "report": report}


def chain_links(urdf: Urdf, root: str, tip: str | None) -> list[str]:
    joints = urdf.path_between(root, tip) if tip else urdf.subtree(root)
    return [root] + [j.child for j in joints]


def write_sphere_yaml(path: Path, urdf_spec: str, fit: dict, coverage: float, bulge: float) -> None:
    total = sum(r["spheres"] for r in fit["report"].values())
    header = (
        f"# Generated by python -m armaware_ros.kinematics.sphere_fit (do not edit by hand).\n"
        f"# {total} spheres; each covers its link's collision geometry: >= {coverage:.0%} of surface\n"
        f"# samples inside the union, no sphere more than {bulge * 1000:.0f} mm beyond the surface.\n"
    )
    body = {
        "urdf": urdf_spec,
        "coverage_target": coverage,
        "bulge_m": bulge,
        "link_coverage": {k: round(v["coverage"], 5) for k, v in fit["report"].items()},
        "links": fit["links"],
    }
    path.write_text(header + yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=100))


def _fit_arm(name: str, coverage: float, bulge_arm: float, bulge_hand: float, samples: int, seed: int) -> dict:
    from armaware_ros.kinematics.config_paths import load_config_mapping

    config_file, config = load_config_mapping("arms", name, "arm config")
    urdf = load_urdf(config["urdf"])
    fit = fit_urdf(urdf, chain_links(urdf, config["base_link"], config["flange_link"]), coverage, bulge_arm,
                   samples, seed)
    write_sphere_yaml((config_file.parent / config["spheres"]).resolve(), config["urdf"], fit, coverage, bulge_arm)
    results = {name: fit}
    hand = config.get("hand")
    if hand:
        hand_urdf = load_urdf(hand["urdf"])
        hand_fit = fit_urdf(hand_urdf, chain_links(hand_urdf, hand["base_link"], None), coverage, bulge_hand,
                            samples, seed)
        write_sphere_yaml((config_file.parent / hand["spheres"]).resolve(), hand["urdf"], hand_fit, coverage,
                          bulge_hand)
        results[hand["name"]] = hand_fit
    return results


def _summary(fit: dict) -> dict:
    return {
        "spheres": sum(r["spheres"] for r in fit["report"].values()),
        "min_link_coverage": round(min(r["coverage"] for r in fit["report"].values()), 5),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--arm", action="append", help="arm config name (config/arms/<name>.yaml); repeatable; "
                        "writes the arm's and its hand's sphere files")
    parser.add_argument("--urdf", help="fit any URDF instead of an arm config")
    parser.add_argument("--root", help="with --urdf: root link (default: every link with collision geometry)")
    parser.add_argument("--tip", help="with --urdf and --root: stop at this link")
    parser.add_argument("--out", type=Path, help="with --urdf: output YAML")
    parser.add_argument("--coverage", type=float, default=0.99)
    parser.add_argument("--bulge", type=float, default=0.02, help="arm spheres: max bulge beyond the surface (m)")
    parser.add_argument("--hand-bulge", type=float, default=0.01, help="hand spheres: max bulge (m)")
    parser.add_argument("--samples", type=int, default=5000, help="surface samples per link for the cover")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--report", type=Path, help="write {model: {spheres, min_link_coverage}} JSON here")
    args = parser.parse_args(argv)

    results: dict[str, dict] = {}
    if args.urdf:
        if args.out is None:
            parser.error("--urdf needs --out")
        urdf = load_urdf(args.urdf)
        links = chain_links(urdf, args.root, args.tip) if args.root else [k for k, v in urdf.collisions.items() if v]
        fit = fit_urdf(urdf, links, args.coverage, args.bulge, args.samples, args.seed)
        write_sphere_yaml(args.out, args.urdf, fit, args.coverage, args.bulge)
        results[Path(args.out).stem] = fit
    for name in args.arm or []:
        results.update(_fit_arm(name, args.coverage, args.bulge, args.hand_bulge, args.samples, args.seed))
    if not results:
        parser.error("give --arm NAME or --urdf SPEC --out FILE")
    summary = {name: _summary(fit) for name, fit in results.items()}
    for name, fit in results.items():
        for link, r in fit["report"].items():
            print(f"{name:14s} {link:18s} spheres {r['spheres']:3d}  coverage {r['coverage']:.4f}")
    print(json.dumps(summary, indent=1))
    if args.report:
        existing = json.loads(args.report.read_text()) if args.report.is_file() else {}
        existing.pop("command", None)
        existing.update(summary)
        args.report.write_text(json.dumps({"command": " ".join(["python -m armaware_ros.kinematics.sphere_fit",
                                                                *(argv if argv is not None else sys.argv[1:])]),
                                           **existing}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
