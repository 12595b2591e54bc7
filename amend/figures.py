"""Figures: cluster projections, mean futures (cluster stage); Fig. 2 radar, sweeps (report)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from sklearn.decomposition import PCA  # noqa: E402

from amend.io import atomic_path  # noqa: E402

MAX_POINTS = 5000  # a seeded subsample keeps the scatter readable and the PNG small
LINE_STYLES = ("-", "--", ":", "-.")  # sweeps: one per group of runs, a colour per column


def latent_projection(latent: np.ndarray, labels: np.ndarray, seed: int) -> Figure:
    """The training latents on their first two principal components, coloured by cluster."""
    rng = np.random.default_rng(seed)
    keep = rng.permutation(len(latent))[:MAX_POINTS]
    points = PCA(n_components=2, random_state=seed).fit_transform(latent)[keep]
    figure, axes = plt.subplots(figsize=(5, 5))
    for c in np.unique(labels):
        mine = labels[keep] == c
        axes.scatter(points[mine, 0], points[mine, 1], s=2, label=f"cluster {c}")
    axes.set(xlabel="PC 1", ylabel="PC 2", title="Pretrained latent of training samples")
    axes.legend(markerscale=4)
    return figure


def mean_futures(futures: np.ndarray, labels: np.ndarray) -> Figure:
    """Each cluster's mean future (N, T_pred, 2) in the normalised agent frame, metres."""
    figure, axes = plt.subplots(figsize=(5, 5))
    for c in np.unique(labels):
        mean = futures[labels == c].mean(0)
        size = int((labels == c).sum())
        axes.plot(mean[:, 0], mean[:, 1], marker=".", label=f"cluster {c} (n={size})")
    axes.plot([0], [0], "k+")
    axes.set(xlabel="x (m)", ylabel="y (m), heading", title="Mean future per cluster")
    axes.set_aspect("equal", adjustable="datalim")
    axes.legend()
    return figure


def expert_radar(fde: np.ndarray, title: str) -> Figure:
    """Paper Fig. 2: minFDE (C_expert, C_cluster) of every expert on every cluster split."""
    n_experts, n_clusters = fde.shape
    angles = np.linspace(0, 2 * np.pi, n_clusters, endpoint=False)
    closed = np.append(angles, angles[0])
    figure, axes = plt.subplots(figsize=(5, 5), subplot_kw={"projection": "polar"})
    for e in range(n_experts):
        axes.plot(closed, np.append(fde[e], fde[e, 0]), marker="o", label=f"expert {e}")
    axes.set_xticks(angles, [f"cluster {c}" for c in range(n_clusters)])
    axes.set_title(title)
    axes.legend(loc="lower right", fontsize="small")
    return figure


def sweep_figure(panels: dict[str, list[pd.DataFrame]], columns: tuple[str, ...]) -> Figure:
    """Test minFDE against each swept parameter: a panel per parameter, a line per column.

    panels: {parameter: its sweeps (``report.studies.sweep_panels``)}; a panel without one
    says so.
    """
    figure, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), squeeze=False)
    for ax, (key, groups) in zip(axes[0], panels.items(), strict=True):
        for g, group in enumerate(groups):
            for c, column in enumerate(columns):
                style = {"color": f"C{c}", "linestyle": LINE_STYLES[g % len(LINE_STYLES)]}
                label = f"{column} ({group['folds'].iloc[0]})"
                ax.plot(group[key].astype(float), group[column], marker="o", label=label, **style)
        ax.set(xlabel=key, ylabel="test minFDE20 (m)")
        if groups:  # below the panel, clear of the lines
            ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.15), ncols=2)
        else:
            ax.text(0.5, 0.5, "no sweep recorded", ha="center", transform=ax.transAxes)
    return figure


def placeholder(text: str) -> Figure:
    """A figure that says why there is none."""
    figure = plt.figure(figsize=(5, 1))
    figure.text(0.5, 0.5, text, ha="center")
    return figure


def save_figure(figure: Figure, path: Path) -> None:
    """PNG through a temporary name, then closed."""
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format="png", dpi=100, bbox_inches="tight")
    plt.close(figure)
