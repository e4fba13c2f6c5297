#!/usr/bin/env bash
# `make setup [ROLE=rt|gpu|all]`: install what is missing and build, idempotently. Quick when
# nothing changed: each step checks first (dpkg for Debian packages, a hash of the requirements
# for the venv, incremental CMake and catkin builds).
#   rt:  the real-time machine: the C++ nodes, the loop and the simulation (the robot's stand-in);
#        no torch, no ONNX Runtime
#   gpu: the perception machine: the models through ONNX Runtime; no simulation
#   all: one machine for everything, training included (the default; what `make test` needs)
# FRUITPACK_TEST=1 adds the test tools (`make test`).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
PY="$VENV/bin/python"
CORE_BUILD="$ROOT/build/core"
CORE_PREFIX="$CORE_BUILD/install"
JOBS="${FRUITPACK_JOBS:-2}"
ROLE="${ROLE:-all}"
case "$ROLE" in
  rt) extras="sim" ;;
  gpu) extras="gpu" ;;
  all) extras="sim,gpu,train" ;;
  *) echo "[setup] ROLE is rt, gpu or all (got '$ROLE')" >&2; exit 2 ;;
esac
[ "${FRUITPACK_TEST:-0}" = "1" ] && extras="$extras,test"

say() { printf '[setup %ds] %s\n' "$SECONDS" "$*" >&2; }  # seconds since setup began
as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

# 1. Debian packages from the one list file.
wanted=$(grep -v '^\s*#' setup/debian-packages.txt | awk 'NF {print $1}')
missing=()
for pkg in $wanted; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${#missing[@]} Debian packages: ${missing[*]}"
  as_root apt-get update -q
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  say "Debian packages: all $(echo "$wanted" | wc -w) present"
fi

# 2. The venv, with Debian's ROS modules visible: fruitpack with its role's extras, each at the
# version setup/constraints.txt pins.
if [ ! -x "$PY" ]; then
  say "creating the venv in .venv"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
stamp="$VENV/.fruitpack-requirements"
want_hash=$( (cat setup/constraints.txt pyproject.toml; echo "$extras") | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want_hash" ]; then
  say "installing fruitpack[$extras] into .venv (role $ROLE)"
  mkdir -p "$ROOT/build"
  pip_log="$ROOT/build/pip_install.log"
  if ! "$PY" -m pip install -q --disable-pip-version-check --no-build-isolation -c setup/constraints.txt \
       -e "$ROOT[$extras]" > "$pip_log" 2>&1; then
    # (pip's notes about local index folders that some machines configure are noise)
    grep -v "^WARNING: Location" "$pip_log" >&2
    say "pip install failed (log: build/pip_install.log)"
    exit 1
  fi
  echo "$want_hash" > "$stamp"
else
  say "venv: requirements up to date"
fi

# 2b. `make bench` only: the reference implementations the benchmarks compare against.
if [ "${FRUITPACK_BENCH:-0}" = "1" ]; then
  bench_stamp="$VENV/.fruitpack-bench-requirements"
  bench_hash=$(cat setup/requirements-bench.txt setup/constraints.txt | sha256sum | cut -d' ' -f1)
  if [ "$(cat "$bench_stamp" 2>/dev/null)" != "$bench_hash" ]; then
    say "installing the benchmarks' reference packages (Open3D)"
    if ! "$PY" -m pip install -q --disable-pip-version-check -r setup/requirements-bench.txt \
         -c setup/constraints.txt > "$ROOT/build/pip_bench.log" 2>&1; then
      grep -v "^WARNING: Location" "$ROOT/build/pip_bench.log" >&2
      exit 1
    fi
    echo "$bench_hash" > "$bench_stamp"
  fi
  # The segmentation benchmark's PyTorch side runs the model with ultralytics in the training venv.
  bash setup/setup-train.sh
fi

# 3. The C++ core: library, gtests and the pybind11 module (placed in src_py/fruitpack).
say "building src_cpp"
mkdir -p "$CORE_BUILD"
cmake -S src_cpp -B "$CORE_BUILD" -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE="$PY" \
  -DCMAKE_INSTALL_PREFIX="$CORE_PREFIX" > "$CORE_BUILD.configure.log" 2>&1 \
  || { cat "$CORE_BUILD.configure.log" >&2; exit 1; }
cmake --build "$CORE_BUILD" -j "$JOBS" > "$CORE_BUILD.build.log" 2>&1 \
  || { cat "$CORE_BUILD.build.log" >&2; exit 1; }
cmake --install "$CORE_BUILD" > /dev/null

# 4. The catkin workspace, with the venv's Python so ROS nodes run in the venv. FRUITPACK_DRIVERS:
# the prefix setup/install-drivers-debian12.sh installed the real drivers into (ros_control and
# ROS 1's pluginlib, for fruitpack_control's plugin), on a lab's rt machine. Debian's ROS
# lives in /usr, which CMake searches anyway; naming it in CMAKE_PREFIX_PATH would make the
# devel space put /usr/lib/python3/dist-packages on PYTHONPATH, ahead of the venv's numpy.
say "building the catkin workspace"
export ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}"
[ -d catkin_ws/.catkin_tools ] || catkin init --workspace catkin_ws > /dev/null
catkin config --workspace catkin_ws --merge-devel \
  --cmake-args -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE="$PY" \
  -DCMAKE_PREFIX_PATH="$CORE_PREFIX${FRUITPACK_DRIVERS:+;$FRUITPACK_DRIVERS}" -DCATKIN_ENABLE_TESTING=ON > /dev/null

if catkin build --workspace catkin_ws -j "$JOBS" --no-status --no-notify --summarize > "$ROOT/build/catkin_build.log" 2>&1; then
  grep -E '^\[build\] (Summary|Runtime)' "$ROOT/build/catkin_build.log" | sed 's/^/[setup] /' >&2
else
  cat "$ROOT/build/catkin_build.log" >&2
  exit 1
fi

say "done: source ./env.sh to use fruitpack in this shell"
