"""docs/results.md from the JSON files under docs/results/ (never from typed-in numbers).

    python -m armaware_ros.evaluation.report

The hand-written part of docs/results.md (method, scenes, protocol, targets, findings) is
everything above the line MARKER; this command keeps it and regenerates everything below it
from bench_*.json, sweep_*.json, case_study_*.json and throughput*.json, each with the command
that produced it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from armaware_ros.evaluation.benchmark import method_table, ranked_text
from armaware_ros.evaluation.machine import machine_tag, machines_text

REPO_ROOT = Path(__file__).resolve().parents[2]
DOCS = REPO_ROOT / "docs"
RESULTS = DOCS / "results"
HEATMAP_METRICS = ("FR", "OSR", "GSR")  # the metrics of sweep.py's heat maps, one PNG each


def _fmt(x, digits=1):
    return "-" if x is None else f"{x:.{digits}f}"


def _machines(report: dict) -> str:
    """', measured on <machine(s)>', or '' where unrecorded."""
    text = machines_text(report.get("machines"))
    return f", measured on {text}" if text else ""


def _machine(description: dict | None) -> str:
    return f", measured on {machine_tag(description)}" if description else ""


def bench_section(path: Path) -> list[str]:
    r = json.loads(path.read_text())
    lines = [f"### {r['arm']} in {r['scene']} (`{path.relative_to(REPO_ROOT)}`)", "",
             f"{r['objects']} test objects x {r['grasps_per_object']} grasps{ranked_text(r)}, model `{r['model']}`, "
             f"execution check {'on' if r.get('gsr', True) else 'off'}{_machines(r)}.", "", f"`{r['command']}`", "",
             *method_table(r["methods"], digits=1)]
    img = DOCS / "images" / f"{path.stem}.png"
    if img.is_file():
        lines += ["", f"![{path.stem}](images/{img.name})"]
    return lines + [""]


def sweep_section(path: Path) -> list[str]:
    s = json.loads(path.read_text())
    keys = [s["param"]] + ([s["param2"]] if s.get("param2") else [])
    lines = [f"### Sweep of {' x '.join(keys)}: {s['arm']} in {s['scene']} (`{path.relative_to(REPO_ROOT)}`)", "",
             f"{s['objects']} objects x {s['grasps_per_object']} grasps, model `{s['model']}`.", "",
             f"`{s['command']}`", "", "| " + " | ".join(keys) + " | CFR | RFR | FR | GSR | SR | OSR | AJP |",
             "|" + "---|" * (len(keys) + 7)]
    for row in s["rows"]:
        lines.append("| " + " | ".join(str(row[k]) for k in keys) + " | " + " | ".join(
            _fmt(row.get(m), 4 if m == "AJP" else 1) for m in ("CFR", "RFR", "FR", "GSR", "SR", "OSR", "AJP")) + " |")
    if s.get("rs"):
        rs = s["rs"]
        lines.append("| RS | " + " | " * (len(keys) - 1) + " | ".join(
            _fmt(rs.get(m), 4 if m == "AJP" else 1) for m in ("CFR", "RFR", "FR", "GSR", "SR", "OSR", "AJP")) + " |")
    for img in sorted((DOCS / "images").glob(f"{path.stem}*.png")):
        if img.stem == path.stem or img.stem[len(path.stem) + 1:] in HEATMAP_METRICS:  # not a suffixed sweep's
            lines += ["", f"![{img.stem}](images/{img.name})"]
    return lines + [""]


def _breakdown(parts: dict[str, float]) -> str:
    """'constraints 1.7 (ik 0.3, ...)': a component's timed parts ('<component>.<part>') after it."""
    top = {k: v for k, v in parts.items() if "." not in k}
    out = []
    for name, seconds in top.items():
        sub = {k.split(".", 1)[1]: v for k, v in parts.items() if k.startswith(name + ".")}
        inner = f" ({', '.join(f'{k} {v:.3f}' for k, v in sub.items())})" if sub else ""
        out.append(f"{name} {seconds:.3f}{inner}")
    return ", ".join(out)


def throughput_section(path: Path) -> list[str]:
    t = json.loads(path.read_text())
    options = t.get("guided_options") or {}
    with_options = f", guided sampler with {options}" if options else ""
    # Since the thirty-sixth session each arm records its own scene (the Panda's S1 is its own); before, one for both.
    scenes = ", ".join(f"{arm} {t[arm]['scene']}" for arm in ("ur5", "panda") if arm in t and "scene" in t[arm])
    lines = [f"### Throughput (`{path.relative_to(REPO_ROOT)}`)", "", f"`{t['command']}`", "",
             f"{t['candidates']} candidates, T_N = {t['steps']}, scene {scenes or t['scene']}, "
             f"{t['threads']} torch thread(s), "
             f"model `{t['model']}`{with_options}{_machine(t.get('machine'))}.", "",
             "| Arm | guided grasps/s | RS grasps/s | guided ms / feasible | RS ms / feasible | "
             "guided ms / successful | RS ms / successful |", "|---|---|---|---|---|---|---|"]
    for arm in ("ur5", "panda"):
        if arm in t:
            a = t[arm]
            lines.append(f"| {arm} | {_fmt(a['grasps_per_s'])} | {_fmt(a['rs_grasps_per_s'])} | "
                         f"{_fmt(a['ms_per_feasible_grasp'], 2)} | {_fmt(a['rs_ms_per_feasible_grasp'], 2)} | "
                         f"{_fmt(a['ms_per_successful_grasp'], 2)} | {_fmt(a['rs_ms_per_successful_grasp'], 2)} |")
    lines += ["", "Time breakdown of one guided call (s):", ""]
    for arm in ("ur5", "panda"):
        if arm in t:
            lines.append(f"- {arm}: {_breakdown(t[arm]['guided']['breakdown_s'])}")
    return lines + [""]


def _case_cell(cases: dict, name: str) -> str:
    """One case-study case: its index and the finished sample's losses, guided / RS."""
    if cases[name] is None:
        return "none"
    g, r = cases["curves"][name]["guided"], cases["curves"][name]["rs"]
    return (f"#{cases[name]}: clearance {1000 * g['clearance'][-1]:.1f} / {1000 * r['clearance'][-1]:.1f} mm, "
            f"f_colli {g['f_colli'][-1]:.4f} / {r['f_colli'][-1]:.4f}, "
            f"f_reach {g['f_reach'][-1]:.5f} / {r['f_reach'][-1]:.5f}"
            + (f", f_joint {g['f_joint'][-1]:.3f} / {r['f_joint'][-1]:.3f}" if r["f_joint"][-1] else ""))


def case_section(path: Path) -> list[str]:
    c = json.loads(path.read_text())
    judged = "after the cloud fit" if c.get("cloud_fit") else "as they leave the denoising (no cloud fit)"
    lines = [f"### Case study ({c['arm']}, object {c['object']}, `{path.relative_to(REPO_ROOT)}`)", "",
             f"`{c['command']}`", "", f"Grasps judged {judged}; losses at q* of x0_hat at the first step, and of the "
             "finished sample (end); mean over the candidates.", "",
             "| Scene | method | feasible % | penetration (mm) first -> end | f_colli first -> end | "
             "f_reach first -> end | f_joint first -> end |", "|---|---|---|---|---|---|---|"]
    for scene, d in c["scenes"].items():
        for m, v in d.items():
            if m == "cases":
                continue
            pen = (f"{1000 * v['penetration'][0]:.1f} -> {1000 * v['penetration'][-1]:.1f}"
                   if "penetration" in v else "-")
            lines.append(f"| {scene} | {m} | {_fmt(v['feasible_pct'])} | {pen} | {v['f_colli'][0]:.4f} -> "
                         f"{v['f_colli'][-1]:.4f} | {v['f_reach'][0]:.4f} -> {v['f_reach'][-1]:.4f} | "
                         f"{v['f_joint'][0]:.4f} -> {v['f_joint'][-1]:.4f} |")
    if any("cases" in d for d in c["scenes"].values()):
        lines += ["", "One start noise per case (the paper's panels): `resolved` is the first start noise that RS "
                  "leaves infeasible and the guidance makes feasible, `unresolved` the first that both leave "
                  "infeasible. Losses of the finished sample, guided / RS:", "",
                  "| Scene | RS infeasible | made feasible by guidance | made infeasible by guidance | "
                  "resolved case | unresolved case |", "|---|---|---|---|---|---|"]
        for scene, d in c["scenes"].items():
            k = d.get("cases")
            if k is None:
                continue
            lines.append(f"| {scene} | {k['rs_infeasible']} of {k['candidates']} | {k['resolved_by_guidance']} | "
                         f"{k['broken_by_guidance']} | {_case_cell(k, 'resolved')} | {_case_cell(k, 'unresolved')} |")
    if c.get("guided_overrides"):
        lines += ["", f"Guided run with {c['guided_overrides']}."]
    stem = path.stem.replace("case_study_", "")
    images = [img for scene in ("s1", "b", "r")
              for img in sorted((DOCS / "images").glob(f"case_study_{stem}_{scene}_*.png"))]
    for img in images:
        lines += ["", f"![{img.stem}](images/{img.name})"]
    return lines + [""]


MARKER = "<!-- generated below: python -m armaware_ros.evaluation.report -->"


def folder_sections(folder: Path) -> list[str]:
    """Benchmark, sweep and case-study sections of every JSON in one folder."""
    lines = []
    for pattern in ("bench_*.json", "ablation_*.json", "calib_*.json"):
        for path in sorted(folder.glob(pattern)):
            lines += bench_section(path)
    for path in sorted(folder.glob("sweep_*.json")):
        if not path.stem.endswith("_bench"):
            lines += sweep_section(path)
    for path in sorted(folder.glob("case_study_*.json")):
        lines += case_section(path)
    return lines


def main(argv: list[str] | None = None) -> int:
    doc = DOCS / "results.md"
    head = doc.read_text().split(MARKER)[0].rstrip() if doc.is_file() else "# Results"
    lines = [head, "", MARKER, "", "## Measured figures", "",
             "Generated from the JSON files under docs/results/ (each names the command that wrote it).", ""]
    lines += folder_sections(RESULTS)
    for path in sorted(RESULTS.glob("throughput*.json"), key=lambda p: (p.name != "throughput.json", p.name)):
        lines += throughput_section(path)
    previous = RESULTS / "previous"
    if previous.is_dir():
        lines += ["## Earlier figures, not rerun", "",
                  f"From `{previous.relative_to(REPO_ROOT)}/`: runs made with earlier code, weights, defaults or "
                  "scenes (each JSON names its command and model); kept for the record, not comparable to the tables "
                  "above. "
                  "The Panda's were judged with the Franka gripper's own geoms still in the MuJoCo robot world "
                  "(removed in the twelfth session). Two scenes have moved since their runs, so their commands "
                  "now run the new scene: the Panda's S1 until the thirty-fifth session (`*_s1_corridor_until_s35*`) "
                  "is `--scene s1_corridor` (the alias s1 means s1_corridor_panda for the Panda since the "
                  "thirty-sixth session), its S4 until the thirty-fourth (`*_s4_until_s34*`) "
                  "`--scene bench/scene_variants/s4_until_s34.yaml`.",
                  ""]
        lines += folder_sections(previous)
    doc.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
