"""`fruitpack train-grasp`: generate grasp data (`gen-grasp-data`), train the grasp network on
CPU within a wall-time budget, and ship the weights with a model card and loss curves.

Samples are local regions of 4096 observed points (camera frame); a batch draws NUM_POINTS of
each, centres them and turns them by a random angle about the optical axis (the top view
seen from another yaw: gravity stays along it), labels turned with them. The held-out shards
(gen-grasp-data's split, fixed by seed before training) validate; the weights whose 50 most confident points per held-out region are most often true
contacts (what the generator keeps) ship."""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from fruitpack.grasping.network_generator import ONNX_NAME, WEIGHTS_NAME
from fruitpack.training import crate_provenance
from fruitpack.workcell import crate

CARD_NAME = "grasp_net.md"


def export(models: Path) -> Path:
    """models/grasp_net.pt -> models/grasp_net.onnx, the graph ONNX Runtime runs."""
    import torch

    from fruitpack.grasping.network import ContactGraspNet, export_onnx

    net = ContactGraspNet()
    net.load_state_dict(torch.load(models / WEIGHTS_NAME, map_location="cpu", weights_only=True))
    export_onnx(net, models / ONNX_NAME)
    return models / ONNX_NAME


def load_shards(files) -> dict[str, np.ndarray]:
    parts = [np.load(f) for f in files]
    keys = ("points", "contact", "approach", "baseline", "width")
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def batch_of(
    data: dict[str, np.ndarray], idx: np.ndarray, rng: np.random.Generator, n_points: int, augment: bool = True
):
    import torch

    from fruitpack.grasping.network import WIDTH_BINS

    pick = np.stack([rng.choice(data["points"].shape[1], n_points, replace=False) for _ in idx])
    rows = np.asarray(idx)[:, None]
    xyz = data["points"][rows, pick].astype(np.float32)
    xyz -= xyz.mean(axis=1, keepdims=True)
    a = data["approach"][rows, pick].astype(np.float32)
    b = data["baseline"][rows, pick].astype(np.float32)
    if augment:
        ang = rng.uniform(0, 2 * np.pi, len(idx))
        c, s = np.cos(ang), np.sin(ang)
        R = np.zeros((len(idx), 3, 3), np.float32)
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        xyz, a, b = (np.einsum("bij,bnj->bni", R, v) for v in (xyz, a, b))
    width = data["width"][rows, pick].astype(np.float32)
    wbin = np.clip(np.digitize(width, WIDTH_BINS.numpy()[1:-1]), 0, len(WIDTH_BINS) - 2)
    t = lambda v: torch.from_numpy(np.ascontiguousarray(v))  # noqa: E731
    return t(xyz), t(data["contact"][rows, pick]), t(a), t(b), t(wbin).long()


def evaluate_loss(model, data, rng, n_points: int, batch: int, max_samples: int = 128) -> dict[str, float]:
    """Mean validation loss, and the precision of the network's 50 most confident points per
    region being true contacts (what inference keeps)."""
    import torch

    from fruitpack.grasping.network import grasp_loss

    model.eval()
    n = min(len(data["points"]), max_samples)
    losses, precisions = [], []
    with torch.no_grad():
        for start in range(0, n, batch):
            idx = np.arange(start, min(start + batch, n))
            xyz, contact, a, b, wbin = batch_of(data, idx, rng, n_points, augment=False)
            pred = model(xyz)
            loss, _ = grasp_loss(pred, contact, a, b, wbin)
            losses.append(float(loss) * len(idx))
            top = pred[0].topk(50, dim=1).indices
            precisions.append(torch.gather(contact.float(), 1, top).mean(1).numpy())
    model.train()
    return {"loss": float(np.sum(losses) / n), "top50_precision": float(np.mean(np.concatenate(precisions)))}


def train(
    data_dir: Path,
    out_dir: Path,
    minutes: float,
    batch: int = 8,
    lr: float = 1e-3,
    seed: int = 0,
    threads: int = 2,
    val_every: int = 100,
) -> dict:
    import torch

    from fruitpack.grasping.network import NUM_POINTS, ContactGraspNet, grasp_loss

    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    from fruitpack.datasets.grasp_shards import split

    parts = split(data_dir)
    if not parts["train"] or not parts["held_out"]:
        raise RuntimeError(
            f"{data_dir} holds {len(parts['train'])} training and {len(parts['held_out'])} held-out shards; "
            "training needs both (gen-grasp-data holds out every 20th block)"
        )
    train_data, val_data = load_shards(parts["train"]), load_shards(parts["held_out"])
    n_train = len(train_data["points"])
    print(
        f"train-grasp: {n_train} training regions, {len(val_data['points'])} held out "
        f"({', '.join(p.name for p in parts['held_out'])})",
        file=sys.stderr,
    )
    model = ContactGraspNet()
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    rng = np.random.default_rng(seed)
    budget = minutes * 60.0
    t0 = time.time()
    log, best, step = [], None, 0
    out_dir.mkdir(parents=True, exist_ok=True)
    best_path = out_dir / WEIGHTS_NAME
    while time.time() - t0 < budget:
        for g in opt.param_groups:  # cosine decay over the time budget
            g["lr"] = lr * 0.5 * (1 + np.cos(np.pi * min((time.time() - t0) / budget, 1.0)))
        idx = rng.choice(n_train, batch, replace=False)
        xyz, contact, a, b, wbin = batch_of(train_data, idx, rng, NUM_POINTS)
        loss, parts = grasp_loss(model(xyz), contact, a, b, wbin)
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        row = {"step": step, "time_s": round(time.time() - t0, 1), "loss": float(loss.detach()), **parts}
        if step % val_every == 0:
            row.update(
                {
                    f"val_{k}": v
                    for k, v in evaluate_loss(model, val_data, np.random.default_rng(1), NUM_POINTS, batch).items()
                }
            )
            print(
                f"train-grasp step {step} {row['time_s']:.0f}s loss {row['loss']:.3f} val {row['val_loss']:.3f} "
                f"top50 precision {row['val_top50_precision']:.3f}",
                file=sys.stderr,
                flush=True,
            )
            if best is None or row["val_top50_precision"] > best["val_top50_precision"]:
                best = dict(row)
                torch.save(model.state_dict(), best_path)
        log.append(row)
    final = evaluate_loss(model, val_data, np.random.default_rng(1), NUM_POINTS, batch)
    if best is None or final["top50_precision"] > best["val_top50_precision"]:
        best = {"step": step, "val_loss": final["loss"], "val_top50_precision": final["top50_precision"]}
        torch.save(model.state_dict(), best_path)
    keys = sorted({k for r in log for k in r}, key=lambda k: (k != "step", k))
    with open(out_dir / "grasp_net_training.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(log)
    plot_curves(log, out_dir / "grasp_net_training.png")
    return {
        "steps": step,
        "minutes": round((time.time() - t0) / 60, 1),
        "batch": batch,
        "lr": lr,
        "seed": seed,
        "train_regions": n_train,
        "val_regions": int(len(val_data["points"])),
        "best": best,
    }


def plot_curves(log, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = np.array([r["step"] for r in log])
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    for k in ("loss", "bce", "geometry", "width"):
        v = np.array([r[k] for r in log])
        k_s = max(1, len(v) // 100)
        ax[0].plot(steps[k_s - 1 :], np.convolve(v, np.ones(k_s) / k_s, mode="valid"), label=k)
    ax[0].set_xlabel("step")
    ax[0].set_title("training loss (running mean)")
    ax[0].legend()
    val = [r for r in log if "val_loss" in r]
    if val:
        ax[1].plot([r["step"] for r in val], [r["val_loss"] for r in val], label="val loss")
        ax[1].plot([r["step"] for r in val], [r["val_top50_precision"] for r in val], label="val top-50 precision")
        ax[1].legend()
    ax[1].set_xlabel("step")
    ax[1].set_title("held-out shard")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def train_grasp(args) -> dict:
    from fruitpack.datasets.grasps import generate

    models = Path(args.models_dir)
    if args.card_only:
        write_card(models)
        return {"weights": str(models / WEIGHTS_NAME), "summary": "card rewritten"}
    if args.export_only:
        return {"weights": str(export(models)), "summary": f"{WEIGHTS_NAME} exported"}
    work = Path(args.work)
    data_dir = work / "data"
    if args.skip_data:
        summary = json.loads((data_dir / "summary.json").read_text())
    else:
        summary = generate(args.scenes, args.seed, data_dir, workers=args.jobs, budget_s=args.data_minutes * 60)
        if summary["scenes"] < args.scenes:
            raise RuntimeError(
                f"the data budget ended after {summary['scenes']} of {args.scenes} scenes; "
                "rerun to resume the data (or --skip-data to train on what is there)"
            )
    result = train(data_dir, work, args.train_minutes, batch=args.batch)
    models.mkdir(parents=True, exist_ok=True)
    for name in (WEIGHTS_NAME, "grasp_net_training.csv", "grasp_net_training.png"):
        (models / name).write_bytes((work / name).read_bytes())
    export(models)
    summary["crate_inner_size"] = crate().inner_size.tolist()
    record = {
        "data": summary,
        "data_minutes": round(summary["wall_s"] / 60, 1),
        "training": result,
        "train_minutes_budget": args.train_minutes,
        "command": "fruitpack train-grasp",
    }
    (models / "grasp_net_training.json").write_text(json.dumps(record, indent=1) + "\n")
    write_card(models)
    return {"weights": str(models / WEIGHTS_NAME), "summary": result["best"]}


EVAL_DIR = "grasp_net_eval"


def plot_success(results, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{r['generator']}\n{r['fruit']}, {r['perception']}" for r in results]
    fig, ax = plt.subplots(figsize=(1.6 * len(results) + 1, 3.2))
    ax.bar(
        labels,
        [r["success_rate"] for r in results],
        color=["C0" if r["generator"] == "network" else "C1" for r in results],
    )
    for i, r in enumerate(results):
        ax.text(i, r["success_rate"] + 0.01, f"{r['success_rate']:.0%}", ha="center")
    ax.axhline(0.9, ls="--", c="k", lw=0.8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("top-grasp success")
    ax.set_title("eval-grasps, free-floating hand (VGN protocol)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_card(models_dir: Path) -> str:
    """models/grasp_net.md from the training record and the eval-grasps results in
    models/grasp_net_eval/ (written by `fruitpack eval-grasps --out models/grasp_net_eval`)."""
    record = json.loads((models_dir / "grasp_net_training.json").read_text())
    data, tr = record["data"], record["training"]
    results = [json.loads(p.read_text()) for p in sorted((models_dir / EVAL_DIR).glob("*/eval_grasps_*.json"))]
    results.sort(
        key=lambda r: (r["perception"] != "model", r["fruit"] != "apple", r["fruit"], r["generator"] != "network")
    )
    if results:
        plot_success(results, models_dir / EVAL_DIR / "success.png")
    rows = "".join(
        f"| {r['generator']} | {r['fruit']} | {r['scenes']} (seeds {r['seed']} to {r['seed'] + r['scenes'] - 1}) | "
        f"{r['perception']} | {r['success_rate']:.0%} | {r['no_grasp_rate']:.0%} | {r['mean_candidates']:.0f} | "
        f"{r['inference_ms']:.0f} ms |\n"
        for r in results
    )
    kinds = ", ".join(f"{k} {v}" for k, v in data["kinds"].items())
    # keys a record from before the field-realism generator (the first shipped model) lacks
    heaps = f"; {data['heap_scenes']} banana heaps" if data.get("heap_scenes") else ""
    fused = (
        f" and {data['fused_per_scene']} fused clouds (the top view and a next-best-view candidate's, "
        f"merged as cloud_fusion does: {data['fused_samples']} of the regions)"
        if data.get("fused_per_scene")
        else ""
    )
    split = (
        f"; every 20th block of 10 scenes held out by seed before training ({data['held_out_samples']} regions)"
        if "held_out_samples" in data
        else "; the last shard held out"
    )
    stem = "; on bananas only across the body, off the end pieces (stem and tips)" if "heap_scenes" in data else ""
    reach = (
        f" and reachable by the arm (IK; {data['unreachable_positives']} positives were not)"
        if data.get("reach_checked")
        else ""
    )
    card = f"""# grasp_net: a Contact-GraspNet-style grasp network for fruit in a crate

Per observed point of the target's local region (2048 points within 0.12 m of the target's
centroid, camera frame): contact confidence, approach vector, baseline vector and width (10
bins to 0.08 m); a contact p gives the grasp TCP = p + w/2 b, +z the approach, +y closing
(SPEC). PointNet++-style backbone (3 set abstractions, 3 feature propagations), our own
PyTorch (`fruitpack.grasping.network`); `grasp_net.pt` is its state dict, `grasp_net.onnx`
its export (the sampling and grouping indices are inputs, computed in C++), which the
`network` generator runs in ONNX Runtime without torch. The generator keeps the 256 most confident contacts on the target (confidence at least 0.02),
opened 1 cm wider than the predicted width each side; selection (collisions, under-table,
workcell, the modified score) follows as for every generator.

| | |
|---|---|
| data | `fruitpack gen-grasp-data`: {data["scenes"]} settled crate scenes in {data.get("realism", "nominal")} realism (seeds {data["seed"]:,} up; {kinds}{heaps}), {data["views_per_scene"]} rendered views each with the depth sensor model{fused}, up to {data["regions_per_view"]} local regions a cloud: {data["samples"]} regions{split} |
| labels | analytic antipodal grasps on the true fruit shapes (primitives or the field profile's convex meshes; friction cone 30 deg, off-centre chords{stem}), positive when collision-free against the scene, the crate and the table on the approach{reach}; mapped to observed points within {data["label_radius_m"] * 1000:.0f} mm |
| label precision | {data["label_precision"]:.1%} of {data["trials"]} positives held in the MuJoCo free-hand trial (close, lift 10 cm, hold 1 s) |
| training | Adam, lr 1e-3 cosine over a {record.get("train_minutes_budget", tr["minutes"])} min budget, batch {tr["batch"]}, seed {tr["seed"]}, random yaw about the optical axis; {tr["steps"]} steps; one shard ({tr["val_regions"]} regions) held out, the weights with the best held-out top-50 contact precision kept (step {tr["best"]["step"]}: loss {tr["best"]["val_loss"]:.3f}, top-50 contact precision {tr["best"]["val_top50_precision"]:.1%}) |
| crate | {crate_provenance(data.get("crate_inner_size"), "training scenes and the held-out figures below")} |
| wall time | data {record["data_minutes"]} min + training {tr["minutes"]} min (2 cores) |
| reproduce | `{record["command"]}` |

## Held-out figures

`fruitpack eval-grasps --fruit F --scenes N --seed S --generator G --out models/{EVAL_DIR}`:
fresh scenes of 10 fruit (seeds below 1,000,000, never in training), the top view segmented
by the shipped fruit_seg model (`model`) or by the sim's true masks (`truth`, grasping
alone); of the 6 most exposed fruit the one whose best grasp scores highest after selection
is the target (fruitpack.yaml `target_candidates`, `target_policy`), and that grasp is
executed with the free-floating hand (pre-grasp 5 cm back, approach, close, lift 10 cm,
hold 1 s). Both generators go through the same detector. The inference settings (256
contacts, 6 targets, the `best` policy) were chosen on apple seeds 5000 to 5059, apart from
the reported ones, after a first run on the reported apple seeds with 64 contacts and the
first of 3 targets that has a grasp gave 79% (14% of scenes without a grasp; the geometric
baseline 72% the same way): on seeds 5000 to 5059 that setting gave 81.7%, 256 contacts and
the best of 6 targets 96.7%. The inference column is the whole detection (up to 6 targets),
measured with the two evaluations side by side on one thread each; the network alone on
2048 points is `fruitpack bench grasp_network`.

| generator | fruit | scenes | perception | success | no grasp | candidates | inference |
|---|---|---|---|---|---|---|---|
{rows}
Plot: `{EVAL_DIR}/success.png`; per-scene outcomes: `{EVAL_DIR}/*/*.jsonl`. Loss curves:
`grasp_net_training.png` (`grasp_net_training.csv`).

## Limits

Trained only on the simulation's primitive fruit (ellipsoids, capsule-chain bananas) with its
depth noise model; the labels ignore the arm (the free hand only), so reachability is the
planner's to check.
"""
    (models_dir / CARD_NAME).write_text(card)
    return card
