"""`fruitpack train-yolo`: generate segmentation data in the simulation, train YOLOv8-seg from
scratch in the training venv, export ONNX and ship it in models/ with its model card.

Data generation runs in `jobs` processes, each on its own seed range (shard k starts at
seed + k * SHARD_SEED_STRIDE); ultralytics reads all shards through one data.yaml."""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from fruitpack import paths
from fruitpack.training import crate_provenance
from fruitpack.workcell import FRUIT_KINDS, crate

SHARD_SEED_STRIDE = 100_000
TRAIN_VENV = paths.REPO_ROOT / "build" / "train-venv"
TRAIN_SCRIPT = Path(__file__).with_name("ultralytics_train.py")
FONT = paths.REPO_ROOT / "setup" / "fonts" / "DejaVuSans.ttf"
MODEL_NAME = "fruit_seg"


def _generate_shard(job):
    from fruitpack.datasets.yolo import generate

    images, seed, out, realism = job
    return generate(images, seed, Path(out), realism=realism)


def generate_shards(images: int, seed: int, out: Path, jobs: int, realism: str = "field") -> list[dict]:
    counts = [images // jobs + (1 if k < images % jobs else 0) for k in range(jobs)]
    shard_jobs = [(n, seed + k * SHARD_SEED_STRIDE, str(out / f"shard{k}"), realism) for k, n in enumerate(counts) if n]
    # Spawned, not forked: a parent holding a GL context (MuJoCo's renderer) must not be copied.
    with ProcessPoolExecutor(max_workers=len(shard_jobs), mp_context=multiprocessing.get_context("spawn")) as pool:
        summaries = list(pool.map(_generate_shard, shard_jobs))
    shards = [Path(j[2]).resolve() for j in shard_jobs]
    (out / "data.yaml").write_text(
        "train:\n"
        + "".join(f"  - {s / 'images' / 'train'}\n" for s in shards)
        + "val:\n"
        + "".join(f"  - {s / 'images' / 'val'}\n" for s in shards)
        + "names:\n"
        + "".join(f"  {i}: {n}\n" for i, n in enumerate(FRUIT_KINDS))
    )
    return summaries


def ensure_train_venv():
    python = TRAIN_VENV / "bin" / "python"
    if not python.exists():
        subprocess.run(["bash", str(paths.REPO_ROOT / "setup" / "setup-train.sh")], check=True)
    return python


def train(
    images: int,
    seed: int,
    imgsz: int,
    hours: float,
    epochs: int,
    batch: int,
    jobs: int,
    work: Path,
    models_dir: Path,
    realism: str = "field",
) -> dict:
    start = time.time()
    python = ensure_train_venv()
    work, models_dir = Path(work).resolve(), Path(models_dir).resolve()  # the trainer runs in `work`
    work.mkdir(parents=True, exist_ok=True)
    data_dir = work / "data"
    if data_dir.exists():
        shutil.rmtree(data_dir)
    data_dir.mkdir(parents=True)
    print(f"train-yolo: generating {images} images from seed {seed} in {jobs} processes", file=sys.stderr)
    shards = generate_shards(images, seed, data_dir, jobs, realism)
    data_s = time.time() - start
    result_file = work / "train_result.json"
    cmd = [
        str(python),
        str(TRAIN_SCRIPT),
        "--data",
        str(data_dir / "data.yaml"),
        "--imgsz",
        str(imgsz),
        "--epochs",
        str(epochs),
        "--batch",
        str(batch),
        "--workers",
        str(jobs),
        "--seed",
        "0",
        "--project",
        str(work / "runs"),
        "--name",
        "train",
        "--config-dir",
        str(work / "ultralytics"),
        "--font",
        str(FONT),
        "--result",
        str(result_file),
        "--repo-root",
        str(paths.REPO_ROOT),
    ]
    if hours:
        cmd += ["--hours", str(hours)]
    print("train-yolo: " + " ".join(cmd), file=sys.stderr)
    env = dict(os.environ, YOLO_OFFLINE="1", PYTHONPATH="")
    subprocess.run(cmd, check=True, env=env, cwd=str(work))
    result = json.loads(result_file.read_text())
    models_dir.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(result["onnx"], models_dir / f"{MODEL_NAME}.onnx")
    shutil.copyfile(result["best_pt"], models_dir / f"{MODEL_NAME}.pt")
    run_dir = Path(result["run_dir"])
    for name in ("results.csv", "results.png"):
        if (run_dir / name).exists():
            shutil.copyfile(run_dir / name, models_dir / f"{MODEL_NAME}_{name}")
    record = {
        "model": result["model"],
        "imgsz": imgsz,
        "classes": list(FRUIT_KINDS),
        "data": {
            "images": sum(s["images"] for s in shards),
            "instances": sum(s["instances"] for s in shards),
            "scene_seeds": [s["scene_seeds"] for s in shards],
            "crate_inner_size": crate().inner_size.tolist(),
        },
        "training": {
            "hours_budget": hours,
            "epochs_cap": epochs,
            "batch": batch,
            "epochs_run": result.get("epochs_run"),
            "train_s": result["train_s"],
            "threads": result.get("threads", 1),
            "val_every_epoch": result.get("val_every_epoch", True),
        },
        "data_s": round(data_s, 1),
        "total_s": round(time.time() - start, 1),
        "val": {k: result[k] for k in ("val_mask_map50", "val_mask_map50_95", "val_box_map50")},
        "command": "fruitpack train-yolo " + " ".join(sys.argv[2:]),
    }
    (models_dir / f"{MODEL_NAME}_training.json").write_text(json.dumps(record, indent=1) + "\n")
    (models_dir / f"{MODEL_NAME}_train_env.txt").write_text(
        subprocess.run([str(python), "-m", "pip", "freeze"], check=True, capture_output=True, text=True).stdout
    )
    write_card(models_dir)
    return record


def write_card(models_dir: Path, eval_images: int = 200, eval_seed: int = 0) -> dict:
    """Evaluate the shipped ONNX model on held-out images and write its model card
    (models/fruit_seg.md) from the training record and these figures."""
    from fruitpack.evaluation.segmentation import evaluate
    from fruitpack.vision.segmentation import make_segmenter

    record = json.loads((models_dir / f"{MODEL_NAME}_training.json").read_text())
    report_dir = models_dir / f"{MODEL_NAME}_eval"
    result = evaluate(make_segmenter("onnx", models_dir / f"{MODEL_NAME}.onnx"), eval_images, eval_seed, report_dir)
    data, training = record["data"], record["training"]
    curves = models_dir / f"{MODEL_NAME}_results.csv"
    if curves.exists():  # one row per epoch run (the checkpoint's own epoch count is reset on stripping)
        training["epochs_run"] = len(curves.read_text().strip().splitlines()) - 1
    seeds = ", ".join(f"{a:,} to {b:,}" for a, b in data["scene_seeds"])
    crate_row = crate_provenance(data.get("crate_inner_size"))
    per_class = ", ".join(f"{k} {v:.3f}" for k, v in result["ap50_per_class"].items())
    card = f"""# fruit_seg: YOLOv8n-seg for the five fruit kinds

Instance segmentation of apple, orange, lemon, peach and banana (class ids in that order) in
the wrist camera's colour image. `{MODEL_NAME}.onnx` (ONNX Runtime, what the segmentation node
runs), `{MODEL_NAME}.pt` (the ultralytics checkpoint, for `backend:=ultralytics` and the benchmark).

| | |
|---|---|
| architecture | {record["model"]} from scratch (no pretrained weights), input {record["imgsz"]} x {record["imgsz"]} |
| input | the crate's (or the tray's) region of the camera image, projected from workcell.yaml through the camera pose (`fruitpack.vision.roi.work_region`, as the segmentation node and the evaluation crop it), letterboxed to {record["imgsz"]} px |
| data | `fruitpack gen-yolo-data` ({data["images"]} images, {data["instances"]} instances): settled simulated scenes, scene seeds {seeds} (training seeds start at 1,000,000), bananas in twice as many scenes as each other kind |
| training | ultralytics, CPU ({training.get("threads", 1)} thread(s)), {training.get("epochs_run")} epochs in a {training["hours_budget"]} h budget, batch {training["batch"]}, seed 0, AdamW (ultralytics `auto`), mosaic off for the last 5 epochs, {"validation after every epoch" if training.get("val_every_epoch", True) else "validated once, after the last epoch"} |
| crate | {crate_row} |
| wall time | data {record["data_s"] / 60:.1f} min + training {training["train_s"] / 60:.1f} min = {record["total_s"] / 60:.1f} min (2 cores; budget 2 h) |
| reproduce | `{record["command"]}` (the training venv is `setup/setup-train.sh`; its exact packages: `{MODEL_NAME}_train_env.txt`) |

## Held-out figures

`fruitpack eval-segmentation --images {eval_images} --seed {eval_seed}`: {eval_images} images generated from scene
seeds below 1,000,000, which training never uses, in workcell.yaml's crate, through ONNX Runtime with the SPEC
thresholds (score 0.05, NMS IoU 0.4):

| metric | value | goal |
|---|---|---|
| mask mAP50 | {result["mask_map50"]:.3f} | >= 0.9 |
| mask mAP50-95 | {result["mask_map50_95"]:.3f} | 0.6 |
| median instance IoU (fruit >= 70% visible) | {result["median_iou"]:.3f} | >= 0.85 |
| share with IoU >= 0.8 (fruit >= 70% visible) | {result["share_visible_iou80"]:.1%} | >= 90% |
| fruit >= 70% visible / all labelled | {result["visible_instances"]} / {result["truth_instances"]} | |
| latency an image (decode included, this CPU) | {result["latency_ms"]:.1f} ms | |

AP50 per class: {per_class}. Ultralytics' validation of the final weights (its own val split):
mask mAP50 {record["val"]["val_mask_map50"]:.3f}, mAP50-95 {record["val"]["val_mask_map50_95"]:.3f}.
Training loss curves: `{MODEL_NAME}_results.png`; the IoU histogram and example masks:
`{MODEL_NAME}_eval/`.

## Limits

Bananas lying side by side along the crate are the weakest class (AP50 above): their boxes
overlap and the masks of neighbours run into each other; the thin stem is often missed.
Trained on the simulation's primitive-geometry fruit under its lighting and colour jitter
only; on real images it needs fine-tuning on real data (or a COCO model through
`backend:=ultralytics`, which maps apple, orange and banana by name).
"""
    (models_dir / f"{MODEL_NAME}.md").write_text(card)
    return result
