"""`fruitpack eval-grading`: the inspection and the defect detector on fresh scenes, against the
sim's truth of every fruit's grade (its drawn defects under grading.yaml).

Scenes of FRUIT_PER_SCENE fruit from seed S up are settled in the realism profile (field: its
defect shares, light and sensor), until N fruit lying in the crate are graded. Each fruit is seen
as the loop sees it: in the crate's top view, its centre estimated from its depth pixels, then
held at the inspection station as a top-down grasp at a random yaw would hold it
(sim.inspection); the detector classifies the crops and the skin map grades the fruit. Rates are
per fruit with Wilson intervals; `inspection_s_per_fruit` is the detector's and skin map's wall
time per fruit (the station's stop and the robot's detour are measured in the shift)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from fruitpack.grading import load_standard
from fruitpack.grading.detector import MODEL_PATH, DefectDetector, View
from fruitpack.grading.settings import GradingSettings
from fruitpack.sim.realism import provenance
from fruitpack.stats import wilson_interval

FRUIT_PER_SCENE = 15


def _views(found) -> list[View]:
    return [View(v.frame.rgb, v.frame.intrinsics.K, v.frame.camera_pose, v.centre, v.R_world_hand) for v in found]


def evaluate(
    fruit: str,
    fruit_count: int,
    seed: int,
    out: Path | None = None,
    realism: str = "field",
    model: Path = MODEL_PATH,
    progress: bool = True,
    settings: GradingSettings | None = None,
) -> dict:
    from fruitpack.sim.inspection import fruit_views
    from fruitpack.sim.scene import sample_scene
    from fruitpack.sim.world import SimWorld

    if seed >= 1_000_000:
        raise ValueError("seeds from 1,000,000 up are training data; evaluate below")
    if fruit_count < 1:
        raise ValueError("--fruit-count must be at least 1")
    standard = load_standard(fruit)
    settings = settings or GradingSettings.from_config()
    detector = DefectDetector(settings, model)
    rng = np.random.default_rng([seed, 0x67726164])
    rows, s, wall = [], seed, 0.0
    bar = tqdm(total=fruit_count, desc="eval-grading", unit="fruit", disable=not progress)
    while len(rows) < fruit_count:
        scene = sample_scene(fruit, FRUIT_PER_SCENE, s, realism=realism)
        world = SimWorld(scene, robot="free_hand")
        world.settle()
        inside = world.inside_crate()
        for i, f in enumerate(scene.fruits):
            if len(rows) >= fruit_count or not inside[i]:
                continue
            found, radius = fruit_views(world, i, float(rng.uniform(-np.pi / 2, np.pi / 2)))
            t = time.perf_counter()
            result = detector.grade(_views(found), radius, standard)
            wall += time.perf_counter() - t
            truth = f.skin_defects()
            rows.append(
                {
                    "seed": s,
                    "fruit": i,
                    "truth": standard.grade(truth),
                    "graded": result.grade,
                    "coverage": result.coverage,
                    "truth_defects": [d.to_dict() for d in truth],
                    "found_defects": [d.to_dict() for d in result.defects],
                }
            )
            bar.update(1)
        world.close()
        s += 1
    bar.close()
    summary = summarise(rows, standard)
    summary.update(
        fruit=fruit,
        seed=seed,
        scenes=s - seed,
        inspection_s_per_fruit=wall / len(rows),
        settings=dict(vars(settings)),
        **provenance(realism),
    )
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "fruit.jsonl", "w") as fh:
            fh.writelines(json.dumps(r) + "\n" for r in rows)
        (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        plot_confusion(summary, out / "confusion.png")
    return summary


def summarise(rows: list[dict], standard) -> dict:
    grades = list(standard.grades)
    reject = standard.reject
    truth = np.array([r["truth"] for r in rows])
    graded = np.array([r["graded"] for r in rows])
    tp = int(np.sum((truth == reject) & (graded == reject)))
    fn = int(np.sum((truth == reject) & (graded != reject)))
    fp = int(np.sum((truth != reject) & (graded == reject)))
    confusion = [[int(np.sum((truth == a) & (graded == b))) for b in grades] for a in grades]
    per_grade = {}
    for g in grades:
        n = int(np.sum(truth == g))
        hit = int(np.sum((truth == g) & (graded == g)))
        called = int(np.sum(graded == g))
        per_grade[g] = {
            "fruit": n,
            "recall": hit / n if n else None,
            "recall_ci95": wilson_interval(hit, n),
            "precision": hit / called if called else None,
            "precision_ci95": wilson_interval(hit, called),
        }
    defective = np.array([bool(r["truth_defects"]) for r in rows])
    found_any = np.array([bool(r["found_defects"]) for r in rows])
    return {
        "graded_fruit": len(rows),
        "rejects": tp + fn,
        "reject_recall": tp / (tp + fn) if tp + fn else None,
        "reject_recall_ci95": wilson_interval(tp, tp + fn),
        "reject_precision": tp / (tp + fp) if tp + fp else None,
        "reject_precision_ci95": wilson_interval(tp, tp + fp),
        # per fruit: a fruit with a true defect in which any defect was found, and the reverse
        # (no match of kind or place: the grade's figures above are the ones that weigh them)
        "defect_recall": float(np.mean(found_any[defective])) if defective.any() else None,
        "defect_precision": float(np.mean(defective[found_any])) if found_any.any() else None,
        "grades": grades,
        "confusion": confusion,  # rows: the truth's grade, columns: the grade given
        "per_grade": per_grade,
        "coverage_median": float(np.median([r["coverage"] for r in rows])),
    }


def plot_confusion(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grades, m = summary["grades"], np.array(summary["confusion"])
    fig, ax = plt.subplots(figsize=(5, 4.2))
    ax.imshow(m / np.maximum(m.sum(axis=1, keepdims=True), 1), cmap="Blues", vmin=0, vmax=1)
    for i in range(len(grades)):
        for j in range(len(grades)):
            ax.text(j, i, str(m[i, j]), ha="center", va="center")
    ax.set_xticks(range(len(grades)), grades, rotation=30)
    ax.set_yticks(range(len(grades)), grades)
    ax.set_xlabel("graded by the inspection")
    ax.set_ylabel("truth (sim)")
    r, lo_hi = summary["reject_recall"], summary["reject_recall_ci95"]
    title = f"{summary['graded_fruit']} fruit; reject recall " + (
        "-" if r is None else f"{r:.0%} [{lo_hi[0]:.0%}, {lo_hi[1]:.0%}]"
    )
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
