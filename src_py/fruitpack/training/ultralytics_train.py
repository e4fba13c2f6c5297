"""Train YOLOv8-seg from scratch with ultralytics and export it to ONNX.

Runs in the separate training venv (torch 2.14.1 + torchvision + ultralytics, made by
`setup/setup-train.sh`), so it imports nothing from fruitpack: `fruitpack train-yolo` calls it
with the dataset it generated. Offline: YOLO_OFFLINE=1 and a font in YOLO_CONFIG_DIR, set up
here before ultralytics is imported; the model is built from its YAML, never downloaded."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path


def _offline_config(config_dir: Path, font: Path):
    config_dir.mkdir(parents=True, exist_ok=True)
    for name in ("Arial.ttf", "Arial.Unicode.ttf"):  # the fonts ultralytics' plots ask for
        if not (config_dir / name).exists():
            shutil.copyfile(font, config_dir / name)
    os.environ["YOLO_OFFLINE"] = "1"
    os.environ["YOLO_CONFIG_DIR"] = str(config_dir)


def _relative(value, root: str):
    """Absolute paths of the training machine in checkpoint metadata, made relative to `root`."""
    if isinstance(value, str) and value.startswith("/"):
        return os.path.relpath(value, root) if value.startswith(root) else os.path.basename(value)
    return value


def scrub_paths(pt: Path, onnx: Path, root: Path):
    """Keep this machine's absolute paths out of the shipped files: the checkpoint's training
    arguments and the ONNX model's description name the data relative to the repository."""
    import onnx as onnx_lib
    import torch

    ckpt = torch.load(pt, map_location="cpu", weights_only=False)
    for key in ("train_args", "args", "git"):
        if isinstance(ckpt.get(key), dict):
            ckpt[key] = {k: _relative(v, str(root)) for k, v in ckpt[key].items()}
    model = ckpt.get("model")
    if isinstance(getattr(model, "args", None), dict):
        model.args = {k: _relative(v, str(root)) for k, v in model.args.items()}
    torch.save(ckpt, pt)
    exported = onnx_lib.load(str(onnx))
    for prop in exported.metadata_props:
        for word in prop.value.split():
            if word.startswith("/"):
                prop.value = prop.value.replace(word, _relative(word, str(root)))
    onnx_lib.save(exported, str(onnx))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--data", type=Path, required=True, help="ultralytics data.yaml")
    p.add_argument("--model", default="yolov8n-seg.yaml", help="model YAML (from scratch)")
    p.add_argument("--imgsz", type=int, default=416)
    p.add_argument("--epochs", type=int, default=100)
    p.add_argument("--hours", type=float, default=None, help="wall-time budget; overrides --epochs")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--val-every-epoch",
        action="store_true",
        help="validate after every epoch (default: only after the last, which leaves the budget to training)",
    )
    p.add_argument("--project", type=Path, required=True, help="run directory parent")
    p.add_argument("--name", default="train")
    p.add_argument("--config-dir", type=Path, required=True)
    p.add_argument("--font", type=Path, required=True)
    p.add_argument("--result", type=Path, required=True, help="JSON file written at the end")
    p.add_argument("--repo-root", type=Path, required=True, help="paths in the shipped files are made relative to it")
    args = p.parse_args(argv)

    _offline_config(args.config_dir, args.font)
    from ultralytics import YOLO  # after the environment is set
    from ultralytics.utils import torch_utils

    # ultralytics trains on CPU with cpu_count - 1 threads (and no loader workers): one thread
    # on a 2-core machine. Every core, as the data loading runs in the training process anyway.
    torch_utils.NUM_THREADS = os.cpu_count() or 1

    start = time.time()
    model = YOLO(args.model, task="segment")
    train_args = dict(
        data=str(args.data),
        imgsz=args.imgsz,
        epochs=args.epochs,
        batch=args.batch,
        workers=args.workers,
        device="cpu",
        amp=False,
        seed=args.seed,
        deterministic=True,
        project=str(args.project.resolve()),
        name=args.name,
        exist_ok=True,
        pretrained=False,
        patience=1000,
        close_mosaic=5,
        plots=True,
        verbose=True,
        val=args.val_every_epoch,
    )
    if args.hours:
        train_args["time"] = args.hours
    model.train(**train_args)
    train_s = time.time() - start
    run_dir = args.project.resolve() / args.name
    best = run_dir / "weights" / "best.pt"
    trained = YOLO(str(best))
    metrics = trained.val(
        data=str(args.data),
        imgsz=args.imgsz,
        batch=args.batch,
        device="cpu",
        project=str(args.project.resolve()),
        name=args.name + "_val",
        exist_ok=True,
        plots=True,
    )
    onnx_path = trained.export(format="onnx", imgsz=args.imgsz, opset=17, simplify=True, dynamic=False)
    scrub_paths(best, Path(onnx_path), args.repo_root.resolve())
    result = {
        "best_pt": str(best),
        "onnx": str(onnx_path),
        "run_dir": str(run_dir),
        "train_s": round(train_s, 1),
        "epochs_run": len((run_dir / "results.csv").read_text().strip().splitlines()) - 1,
        "val_mask_map50": float(metrics.seg.map50),
        "val_mask_map50_95": float(metrics.seg.map),
        "val_box_map50": float(metrics.box.map50),
        "imgsz": args.imgsz,
        "model": args.model,
        "threads": torch_utils.NUM_THREADS,
        "val_every_epoch": args.val_every_epoch,
    }
    args.result.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
