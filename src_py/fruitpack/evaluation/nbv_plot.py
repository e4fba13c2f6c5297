"""eval-nbv's figure: per policy, the coverage added and the grasp success, and gain against
list scene by scene."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_outcomes(path: Path, outcomes: list, result: dict) -> None:
    """Per policy (outcomes: NbvSceneOutcome), the coverage added (mean and 95 % interval over
    scenes) and the grasp success (Wilson 95 %); and per scene, gain's coverage against list's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result["policies"])
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(14, 4))
    for k, name in enumerate(names):
        added = np.array([o.policies[name].coverage_after - o.coverage_before for o in outcomes])
        half = 1.96 * added.std(ddof=1) / np.sqrt(len(added)) if len(added) > 1 else 0.0
        a.bar(k, added.mean(), yerr=half, color="tab:green" if name.startswith("gain") else "0.6", capsize=3)
        p = result["policies"][name]
        if p["grasp_success"] is not None:
            lo, hi = p["grasp_success_ci95"]
            b.bar(k, p["grasp_success"], yerr=[[p["grasp_success"] - lo], [hi - p["grasp_success"]]], capsize=3)
    for ax, label in ((a, "coverage added (share of the true surface)"), (b, "grasp success")):
        ax.set_xticks(range(len(names)), names, rotation=30, fontsize=8)
        ax.set_ylabel(label)
    a.set_title(f"{result['fruit']}, {len(outcomes)} scenes, top view {result['coverage_before']:.3f}")
    b.set_title("free-hand trial of the best grasp on the target")
    if all(result["policies"][n]["grasp_success"] is None for n in names):
        b.text(0.5, 0.5, "no grasp trials (--no-grasps)", ha="center", transform=b.transAxes)
    if {"gain", "list"} <= set(names):
        x = [o.policies["list"].coverage_after for o in outcomes]
        y = [o.policies["gain"].coverage_after for o in outcomes]
        c.scatter(x, y, s=10)
        c.plot([0, 1], [0, 1], color="0.5", lw=0.8)
        c.set_xlabel("coverage after the list's view")
        c.set_ylabel("coverage after gain's view")
        d, ci = result["paired"]["gain_minus_list_coverage"], result["paired"]["gain_minus_list_coverage_ci95"]
        c.set_title(f"gain - list: {d:+.3f} [{ci[0]:+.3f}, {ci[1]:+.3f}]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
