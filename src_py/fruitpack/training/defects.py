"""`fruitpack train-defects`: the defect detector, a small U-Net over gen-defect-data's crops
(4 channels: RGB and the fruit's projected disc; 5 classes per pixel: background, skin, bruise,
rot, scar), trained on CPU within a wall-time budget and exported to ONNX for the runtime
(grading.detector). The last shard is held out (its scenes' seeds fixed before training) and
only reported; the one before it validates: the weights with its best mean IoU over the defect
classes ship."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from fruitpack.grading.crops import CROP
from fruitpack.grading.skin_map import CLASSES

ONNX_NAME = "defect_net.onnx"
CARD_NAME = "defect_net.md"


def build_net(width: int = 12):
    import torch
    from torch import nn

    def block(a, b):
        return nn.Sequential(
            nn.Conv2d(a, b, 3, padding=1), nn.BatchNorm2d(b), nn.ReLU(), nn.Conv2d(b, b, 3, padding=1), nn.ReLU()
        )

    class UNet(nn.Module):
        def __init__(self):
            super().__init__()
            w = width
            self.d1, self.d2, self.d3 = block(4, w), block(w, 2 * w), block(2 * w, 4 * w)
            self.pool = nn.MaxPool2d(2)
            self.u2 = nn.ConvTranspose2d(4 * w, 2 * w, 2, stride=2)
            self.c2 = block(4 * w, 2 * w)
            self.u1 = nn.ConvTranspose2d(2 * w, w, 2, stride=2)
            self.c1 = block(2 * w, w)
            self.head = nn.Conv2d(w, len(CLASSES), 1)

        def forward(self, x):
            a = self.d1(x)
            b = self.d2(self.pool(a))
            c = self.d3(self.pool(b))
            b = self.c2(torch.cat([self.u2(c), b], 1))
            a = self.c1(torch.cat([self.u1(b), a], 1))
            return self.head(a)

    return UNet()


def load(data_dir: Path) -> tuple[dict, dict, dict]:
    """(train, validation, held-out): the last shard is held out, the one before validates."""
    files = sorted(Path(data_dir).glob("shard_*.npz"))
    if len(files) < 3:
        raise RuntimeError(f"{data_dir}: need at least three shards of gen-defect-data (validation, held out)")

    def cat(fs):
        parts = [np.load(f) for f in fs]
        return {k: np.concatenate([p[k] for p in parts]) for k in ("x", "y", "view", "seed")}

    return cat(files[:-2]), cat(files[-2:-1]), cat(files[-1:])


def iou_per_class(pred: np.ndarray, truth: np.ndarray) -> list[float | None]:
    out = []
    for c in range(len(CLASSES)):
        union = np.sum((pred == c) | (truth == c))
        out.append(None if union == 0 else float(np.sum((pred == c) & (truth == c)) / union))
    return out


def bootstrap_iou(pred: np.ndarray, truth: np.ndarray, rng, rounds: int = 200) -> list:
    """95 % intervals of each class's IoU, resampling whole crops (pixels of a crop are not
    independent)."""
    n = len(pred)
    inter = np.array([[np.sum((p == c) & (t == c)) for c in range(len(CLASSES))] for p, t in zip(pred, truth)])
    union = np.array([[np.sum((p == c) | (t == c)) for c in range(len(CLASSES))] for p, t in zip(pred, truth)])
    draws = []
    for _ in range(rounds):
        i = rng.integers(n, size=n)
        u = union[i].sum(axis=0)
        draws.append(np.where(u > 0, inter[i].sum(axis=0) / np.maximum(u, 1), np.nan))
    lo, hi = np.nanpercentile(np.array(draws), [2.5, 97.5], axis=0)
    return [None if np.isnan(a) else [float(a), float(b)] for a, b in zip(lo, hi)]


def predict(net, x: np.ndarray, batch: int = 64) -> np.ndarray:
    import torch

    net.eval()
    out = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            out.append(net(torch.from_numpy(x[i : i + batch].astype(np.float32))).argmax(1).numpy())
    return np.concatenate(out).astype(np.int8)


def _augment(x: np.ndarray, y: np.ndarray, rng: np.random.Generator):
    """Flips, quarter turns, and a brightness and colour gain per crop (RGB channels only)."""
    k = int(rng.integers(4))
    x, y = np.rot90(x, k, axes=(2, 3)), np.rot90(y, k, axes=(1, 2))
    if rng.random() < 0.5:
        x, y = x[:, :, :, ::-1], y[:, :, ::-1]
    gain = rng.uniform(0.8, 1.2, (len(x), 3, 1, 1)) * rng.uniform(0.85, 1.15, (len(x), 1, 1, 1))
    x = x.copy()
    x[:, :3] = np.clip(x[:, :3] * gain, 0.0, 1.0)
    return np.ascontiguousarray(x), np.ascontiguousarray(y)


def train(data_dir: Path, out_dir: Path, minutes: float, seed: int = 0, batch: int = 32, log=print) -> dict:
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    tr, va, ho = load(data_dir)
    x_tr, y_tr = tr["x"].astype(np.float32), tr["y"].astype(np.int64)
    x_va, y_va = va["x"].astype(np.float32), va["y"]
    x_ho, y_ho = ho["x"].astype(np.float32), ho["y"]
    net = build_net()
    # Defect pixels are a few percent of the crops: weigh each class by the inverse square root
    # of its share, so that the rare ones count without the loss chasing single pixels.
    share = np.bincount(y_tr.ravel(), minlength=len(CLASSES)) / y_tr.size
    weight = torch.tensor(1.0 / np.sqrt(np.maximum(share, 1e-4)), dtype=torch.float32)
    weight /= weight.mean()
    loss_fn = torch.nn.CrossEntropyLoss(weight=weight)
    opt = torch.optim.AdamW(net.parameters(), lr=2e-3, weight_decay=1e-4)
    start, epoch, best, history = time.time(), 0, -1.0, []
    out_dir.mkdir(parents=True, exist_ok=True)
    while time.time() - start < minutes * 60:
        net.train()
        order = rng.permutation(len(x_tr))
        total = 0.0
        for i in range(0, len(order), batch):
            idx = order[i : i + batch]
            xb, yb = _augment(x_tr[idx], y_tr[idx], rng)
            opt.zero_grad()
            loss = loss_fn(net(torch.from_numpy(xb)), torch.from_numpy(yb))
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
            if time.time() - start > minutes * 60:
                break
        epoch += 1
        iou = iou_per_class(predict(net, x_va), y_va)
        defect_iou = float(np.mean([v for v in iou[2:] if v is not None]))
        history.append({"epoch": epoch, "loss": total / len(order), "iou": iou, "defect_miou": defect_iou})
        log(
            f"epoch {epoch}: loss {total / len(order):.3f}, held-out IoU {['-' if v is None else f'{v:.2f}' for v in iou]}"
        )
        if defect_iou > best:
            best = defect_iou
            torch.save(net.state_dict(), out_dir / "defect_net.pt")
    net.load_state_dict(torch.load(out_dir / "defect_net.pt", weights_only=True))
    export_onnx(net, out_dir / ONNX_NAME)
    pred = predict(net, x_ho)
    result = {
        "epochs": epoch,
        "minutes": (time.time() - start) / 60,
        "train_crops": len(x_tr),
        "validation_crops": len(x_va),
        "heldout_crops": len(x_ho),
        "heldout_seeds": sorted({int(s) for s in ho["seed"]}),
        "best_defect_miou": best,  # validation's
        "class_weights": [float(w) for w in weight],
        "heldout_iou": dict(zip(CLASSES, iou_per_class(pred, y_ho))),
        "heldout_iou_ci95": dict(zip(CLASSES, bootstrap_iou(pred, y_ho, rng))),
        "history": history,
    }
    (out_dir / "train_log.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def export_onnx(net, path: Path) -> None:
    import torch

    net.eval()
    dummy = torch.zeros(1, 4, CROP, CROP)
    torch.onnx.export(
        net,
        dummy,
        str(path),
        input_names=["crops"],
        output_names=["logits"],
        dynamic_axes={"crops": {0: "n"}, "logits": {0: "n"}},
        opset_version=17,
        dynamo=False,
    )


def train_defects(args) -> dict:
    """gen-defect-data into --work/data (resumed), train, ship the ONNX model and its card."""
    import shutil

    from fruitpack.datasets.defects import generate

    if args.seed < 1_000_000:
        raise ValueError("training scenes use seeds from 1,000,000 up")
    work = Path(args.work)
    t0 = time.time()
    data = generate(work / "data", args.scenes, boost=args.boost, seed0=args.seed)
    data_min = (time.time() - t0) / 60
    result = train(work / "data", work / "model", args.minutes)
    models = Path(args.models_dir)
    models.mkdir(parents=True, exist_ok=True)
    shutil.copy(work / "model" / ONNX_NAME, models / ONNX_NAME)
    record = {
        "data": data,
        "data_minutes": data_min,
        "command": f"fruitpack train-defects --scenes {args.scenes} --seed {args.seed} --boost {args.boost} "
        f"--minutes {args.minutes}",
        **{k: v for k, v in result.items() if k != "history"},
    }
    (models / "defect_net_training.json").write_text(json.dumps(record, indent=1) + "\n")
    plot_curves(result["history"], models / "defect_net_curves.png")
    write_card(models)
    iou = result["heldout_iou"]
    summary = ", ".join(f"{k} IoU {v:.2f}" for k, v in iou.items() if v is not None)
    return {"model": str(models / ONNX_NAME), "summary": summary, **record}


def plot_curves(history: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    e = [h["epoch"] for h in history]
    a.plot(e, [h["loss"] for h in history])
    a.set_xlabel("epoch")
    a.set_ylabel("training loss")
    for c, name in enumerate(CLASSES[1:], start=1):
        b.plot(e, [h["iou"][c] if h["iou"][c] is not None else np.nan for h in history], label=name)
    b.set_xlabel("epoch")
    b.set_ylabel("held-out IoU")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


EVAL_DIR = "defect_net_eval"  # eval-grading on development seeds: `--out models/defect_net_eval`


def write_card(models: Path) -> str:
    """models/defect_net.md from the training record and, when there, the eval-grading summary
    of models/defect_net_eval/ (development seeds)."""
    r = json.loads((Path(models) / "defect_net_training.json").read_text())
    d = r["data"]
    px = d["pixels_per_class"]
    share = ", ".join(f"{c} {100 * n / sum(px):.2f} %" for c, n in zip(CLASSES, px))
    iou_rows = "".join(
        f"| {c} | {v:.3f} | [{ci[0]:.3f}, {ci[1]:.3f}] |\n"
        for c, v, ci in ((c, r["heldout_iou"][c], r["heldout_iou_ci95"][c]) for c in CLASSES)
        if v is not None
    )
    validated = "validation_crops" in r  # a record from before the validation shard: chosen on the held-out one
    split_note = (
        "; the shard before it validates (the epoch kept)"
        if validated
        else ("; the epoch kept was chosen on it too, so its figures below are optimistic")
    )
    select_on = "validation" if validated else "held-out"
    evaluation = ""
    e = Path(models) / EVAL_DIR / "summary.json"
    if e.exists():
        s = json.loads(e.read_text())

        def rate(k):
            v, ci = s[k], s[k + "_ci95"]
            return "-" if v is None else f"{v:.1%} [{ci[0]:.1%}, {ci[1]:.1%}]"

        evaluation = f"""
## In the inspection, development seeds

`fruitpack eval-grading --fruit apple --fruit-count {s["graded_fruit"]} --seed {s["seed"]} --out models/defect_net_eval`
({s["scenes"]} field scenes, the profile's own defect shares; code {s["code_version"]}; fruitpack.yaml
grading: {", ".join(f"{k} {v}" for k, v in s.get("settings", {}).items())}): of
{s["rejects"]} rejects in truth, recall {rate("reject_recall")}, precision {rate("reject_precision")};
skin seen per fruit {s["coverage_median"]:.0%} (median); {1000 * s["inspection_s_per_fruit"]:.0f} ms of
detector and skin map a fruit. The benchmark's figures are in `results/eval_grading/`.
"""
    card = f"""# defect_net: skin defects of a held fruit, per pixel

A small U-Net (3 levels, 12-48 channels, our own PyTorch: `fruitpack.training.defects`) over a
{CROP} x {CROP} crop about one fruit's projection, RGB and the projected disc of the fruit (which
fruit of the crop is meant); per pixel one of {", ".join(CLASSES)}. `defect_net.onnx` runs in
ONNX Runtime (`fruitpack.grading.detector`), batched over a fruit's views; the skin map
(`fruitpack.grading.skin_map`) turns the views' classes into defects and grading.yaml into a grade.

| | |
|---|---|
| data | `fruitpack gen-defect-data` inside `train-defects`: {d["scenes"]} field crates of 15 apples, seeds {d["seed0"]:,} up, every defect share of realism.yaml times {d["boost"]:g}; per fruit its crop in the crate's top view and in each inspection camera, held as a top-down grasp at a random yaw holds it; {d["crops"]} crops; pixels {share} |
| split | the last shard (10 scenes, seeds {r["heldout_seeds"][0]:,} to {r["heldout_seeds"][-1]:,}) held out before training{split_note} |
| training | AdamW lr 2e-3, batch 32, class weights 1/sqrt(share), flips, quarter turns and colour gains; {r["epochs"]} epochs (the last cut by the budget) in {r["minutes"]:.1f} min; the epoch with the best {select_on} mean IoU of the defect classes kept ({r["best_defect_miou"]:.3f}) |
| wall time | data {r["data_minutes"]:.1f} min + training {r["minutes"]:.1f} min (2 cores, CPU) |
| reproduce | `{r["command"]}` |

## Held-out pixels

| class | IoU | 95 % interval (crops resampled) |
|---|---|---|
{iou_rows}{evaluation}"""
    (Path(models) / CARD_NAME).write_text(card)
    return card
