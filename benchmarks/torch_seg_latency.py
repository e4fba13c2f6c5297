"""The PyTorch side of the `segmentation` benchmark, run in the training venv (ultralytics and
torchvision live there): forward latency of the shipped .pt model at each size, and ONNX
exports at those sizes for the ONNX Runtime side. Prints one JSON object."""

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--model", type=Path, required=True)
    p.add_argument("--sizes", type=int, nargs="+", required=True)
    p.add_argument("--export-dir", type=Path, required=True)
    p.add_argument("--repeats", type=int, default=20)
    args = p.parse_args()
    import torch
    from ultralytics import YOLO

    threads = os.cpu_count()
    torch.set_num_threads(threads)
    out = {"torch": torch.__version__, "threads": threads, "forward_ms": {}, "onnx": {}}
    yolo = YOLO(str(args.model), task="segment")
    net = yolo.model.fuse().eval()
    for size in args.sizes:
        x = torch.rand(1, 3, size, size)
        times = []
        with torch.inference_mode():
            for _ in range(3):
                net(x)
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                net(x)
                times.append((time.perf_counter() - t0) * 1000)
        out["forward_ms"][str(size)] = sorted(times)[len(times) // 2]
    args.export_dir.mkdir(parents=True, exist_ok=True)
    # ultralytics exports next to the .pt it loads: export from a copy, never beside the
    # shipped model (which would overwrite models/fruit_seg.onnx).
    copy = args.export_dir / args.model.name
    shutil.copyfile(args.model, copy)
    for size in args.sizes:
        exported = YOLO(str(copy), task="segment").export(
            format="onnx", imgsz=size, opset=17, simplify=True, dynamic=False, verbose=False
        )
        target = args.export_dir / f"{args.model.stem}_{size}.onnx"
        os.replace(exported, target)
        out["onnx"][str(size)] = str(target)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
