#!/usr/bin/env bash
# The training venv (build/train-venv) for `fruitpack train-yolo` and the segmentation
# benchmark's PyTorch side: ultralytics with torch 2.14.1 and torchvision 0.29.1 (pip takes
# both from this machine's disk). Separate from .venv, whose torch 2.13.0 CPU wheel cannot load
# PyPI's torchvision and whose ROS modules need numpy 1.x. Re-installs only when
# requirements-train.txt changes.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/build/train-venv"
STAMP="$VENV/.fruitpack-train-requirements"
HASH=$(sha256sum "$ROOT/setup/requirements-train.txt" | cut -d' ' -f1)
if [ -x "$VENV/bin/python" ] && [ "$(cat "$STAMP" 2>/dev/null)" = "$HASH" ]; then
  exit 0
fi
echo "== fruitpack setup: the training venv (torch 2.14.1, torchvision, ultralytics; several GB)" >&2
mkdir -p "$ROOT/build"
# Debian's Python 3.11 whatever the caller's environment: from inside env.sh (as
# `fruitpack train-yolo` calls this) python3 is .venv's, and ROS's PYTHONPATH makes ensurepip fail.
unset PYTHONPATH VIRTUAL_ENV
/usr/bin/python3 -m venv --clear "$VENV"
"$VENV/bin/pip" install -q --disable-pip-version-check -r "$ROOT/setup/requirements-train.txt" \
  > "$ROOT/build/pip_train.log" 2>&1 || { grep -v "^WARNING: Location" "$ROOT/build/pip_train.log" >&2; exit 1; }
# ultralytics writes its settings on import: keep them in the build tree, offline.
YOLO_OFFLINE=1 YOLO_CONFIG_DIR="$ROOT/build/ultralytics-config" \
  "$VENV/bin/python" -c "import torch, torchvision, ultralytics; print('train venv:', torch.__version__, torchvision.__version__, ultralytics.__version__)"
echo "$HASH" > "$STAMP"
