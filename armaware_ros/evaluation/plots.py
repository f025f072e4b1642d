"""PNG figures from the benchmark's JSON files and from sampling histories (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

BAR_METRICS = ("CFR", "RFR", "FR", "GSR", "SR", "OSR")


def plot_metric_bars(report: dict, path: str | Path) -> Path:
    """Grouped bars: one group per metric, one bar per method (percent)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    labels = list(report["methods"])
    fig, ax = plt.subplots(figsize=(max(6.0, 1.4 * len(BAR_METRICS) * max(1, len(labels)) / 3), 3.6))
    width = 0.8 / max(1, len(labels))
    xs = np.arange(len(BAR_METRICS))
    for i, label in enumerate(labels):
        m = report["methods"][label]
        vals = [m.get(k) if m.get(k) is not None else 0.0 for k in BAR_METRICS]
        bars = ax.bar(xs + (i - (len(labels) - 1) / 2) * width, vals, width, label=label)
        for b, v in zip(bars, vals, strict=True):
            ax.text(b.get_x() + b.get_width() / 2, v + 1, f"{v:.0f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(xs, BAR_METRICS)
    ax.set_ylim(0, 110)
    ax.set_ylabel("%")
    ax.set_title(f"{report['arm']} in {report['scene']}: {report['objects']} objects x "
                 f"{report['grasps_per_object']} grasps ({report['model']})", fontsize=9)
    ax.legend(fontsize=7, ncol=min(4, len(labels)))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_loss_curves(curves: dict[str, dict], path: str | Path, title: str = "",
                     cases: dict[str, int] | None = None, last_is_final: bool = False,
                     keys: tuple[str, ...] = ("f_colli", "f_reach", "f_joint")) -> Path:
    """Constraint losses at q* over the denoising steps (the paper's case-study panels).

    curves: {method label: {loss key: (steps, B) array}}, e.g. SampleResult.history. The top
    row averages each loss over the candidates; with `cases` ({case label: candidate index}) a
    second row draws those candidates alone (one start noise per case, every method), as the
    paper's figure does. Each panel is normalized by its largest value. last_is_final: the last
    row of every array is the finished sample rather than a denoising step. keys: the losses to
    draw, those that are zero throughout left out."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = [k for k in keys if any(k in h and float(np.abs(h[k]).max()) > 0 for h in curves.values())]
    cases = {label: i for label, i in (cases or {}).items() if i is not None}
    rows = 2 if cases else 1
    fig, axes = plt.subplots(rows, len(keys), figsize=(3.6 * len(keys), 3.0 * rows), squeeze=False)
    colours = {label: f"C{n}" for n, label in enumerate(curves)}
    styles = ("-", "--", ":", "-.")

    def axis(ax, key, n_steps, heading):
        ticks = np.arange(1, n_steps + 1)
        labels = [str(t) for t in ticks]
        if last_is_final:
            labels[-1] = "end"
        ax.set_xticks(ticks, labels, fontsize=7)
        ax.set_xlabel("denoising step (T_N ... 1)")
        ax.set_title(f"{heading}normalized {key}", fontsize=9)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)

    for ax, key in zip(axes[0], keys, strict=True):
        peak = max(float(np.max(h[key].mean(axis=1))) for h in curves.values()) or 1.0
        for label, h in curves.items():
            steps = np.arange(1, h[key].shape[0] + 1)
            ax.plot(steps, h[key].mean(axis=1) / peak, marker="o", ms=3, label=label, color=colours[label])
        axis(ax, key, h[key].shape[0], "mean, ")
    if cases:
        for ax, key in zip(axes[1], keys, strict=True):
            peak = max(float(np.max(h[key][:, i])) for h in curves.values() for i in cases.values()) or 1.0
            for (case, i), style in zip(cases.items(), styles, strict=False):  # at most len(styles) cases
                for label, h in curves.items():
                    steps = np.arange(1, h[key].shape[0] + 1)
                    ax.plot(steps, h[key][:, i] / peak, style, marker="o", ms=3, color=colours[label],
                            label=f"{label}, {case} #{i}")
            axis(ax, key, h[key].shape[0], "one start noise, ")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_sweep(rows: list[dict], parameter: str, path: str | Path, metrics=("FR", "GSR", "SR", "OSR"),
               title: str = "", reference: dict | None = None) -> Path:
    """Metrics against one swept parameter: rows = [{parameter: value, metric: pct, ...}];
    reference (RS's metrics of the same run), where given: its FR as a dashed line in FR's colour."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = sorted(rows, key=lambda r: r[parameter])
    xs = [r[parameter] for r in rows]
    fig, ax = plt.subplots(figsize=(4.2, 3.0))
    for m in metrics:
        line, = ax.plot(xs, [r.get(m) if r.get(m) is not None else np.nan for r in rows], marker="o", label=m)
        if m == "FR" and reference and reference.get("FR") is not None:
            ax.axhline(reference["FR"], color=line.get_color(), linestyle="--", linewidth=1, label="FR of RS")
    ax.set_xlabel(parameter)
    ax.set_ylabel("%")
    if all(isinstance(x, (int, float)) and x > 0 for x in xs) and max(xs) / max(min(xs), 1e-12) > 20:
        ax.set_xscale("log")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_heatmap(grid: np.ndarray, rows: list, cols: list, row_name: str, col_name: str, path: str | Path,
                 title: str = "") -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(4.2, 3.4))
    im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0, vmax=100)
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", color="w", fontsize=8)
    ax.set_xticks(range(len(cols)), [str(c) for c in cols])
    ax.set_yticks(range(len(rows)), [str(r) for r in rows])
    ax.set_xlabel(col_name)
    ax.set_ylabel(row_name)
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="%")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_protocols(rows: list[tuple[str, dict, dict]], metric: str, path: str | Path, ranked: str,
                   target: float | None = None) -> Path:
    """One group of bars per scene: `metric` of each method in the paper's protocol (every sample
    judged) and as grasp_server returns them (ranked, e.g. "10 ranked of 40", names those bars).
    rows: (scene label, {method: value} judged on every sample, {method: value} ranked), the same
    methods in every row; target: a dashed line at the issue's bar, if any."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    methods = list(rows[0][1])
    for scene, every, rank in rows:
        if list(every) != methods or list(rank) != methods:
            raise ValueError(f"plot_protocols: scene '{scene}' has methods {list(every)} / {list(rank)}, "
                             f"expected {methods} in both")
    series = [(f"{m}, every sample", 1, m) for m in methods] + [(f"{m}, {ranked}", 2, m) for m in methods]
    fig, ax = plt.subplots(figsize=(max(7.0, 1.3 * len(rows)), 3.6))
    width = 0.8 / len(series)
    xs = np.arange(len(rows))
    for i, (label, which, method) in enumerate(series):
        vals = [r[which][method] for r in rows]
        bars = ax.bar(xs + (i - (len(series) - 1) / 2) * width, vals, width, label=label,
                      color=f"C{methods.index(method)}", alpha=0.45 if which == 1 else 1.0)
        for b, v in zip(bars, vals, strict=True):
            ax.text(b.get_x() + b.get_width() / 2, v + 1, f"{v:.0f}", ha="center", va="bottom", fontsize=6)
    if target is not None:
        ax.axhline(target, color="grey", lw=0.8, ls="--")
    ax.set_xticks(xs, [r[0] for r in rows], fontsize=8)
    ax.set_ylim(0, 122)
    ax.set_ylabel(f"{metric} %")
    ax.set_title(f"{metric}: the sampler's samples against what grasp_server returns", fontsize=9)
    ax.legend(fontsize=7, ncol=len(series), loc="upper center")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
