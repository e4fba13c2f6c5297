#!/usr/bin/env bash
# The real cell's drivers on Debian 12, which packages none of them: franka_ros (with libfranka
# and ros_control) on the rt machine, realsense-ros (with librealsense) on the gpu machine, and
# the real-time kernel. Debian's pluginlib and class_loader are ROS 2's, so ROS 1's are built
# too, in the same overlay. Scripted for a lab's machines; fruitpack's CI never runs it (it
# checks the plan with --dry-run).
#
#   setup/install-drivers-debian12.sh [--role rt|gpu|all] [--prefix DIR] [--jobs N] [--dry-run]
#
# Then, on that machine: `FRUITPACK_DRIVERS=DIR/ws/devel make setup ROLE=<role>` (fruitpack's
# workspace builds against the overlay; fruitpack_control's plugin needs ros_control), and
# `fruitpack check-hw-launch` names anything still missing.
#
# Versions, and why (docs/hardware.md):
#   libfranka 0.9.2     the Panda (FER) supports libfranka < 0.10; 0.10 and later are for the FR3
#   franka_ros 0.10.1   its CHANGELOG: requires libfranka >= 0.8.0 (the last ROS 1 release line)
#   librealsense 2.50.0 the last release validated with the L515 (2.55 removed L500 support)
#   realsense-ros 2.3.2 the ROS 1 wrapper released to match librealsense 2.50.0
#   linux-image-rt-amd64 Debian's PREEMPT_RT kernel: libfranka's 1 kHz loop needs it
set -euo pipefail

ROLE=all
PREFIX="${HOME}/fruitpack-drivers"
JOBS=2
DRY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --role) ROLE="$2"; shift 2 ;;
    --prefix) PREFIX="$2"; shift 2 ;;
    --jobs) JOBS="$2"; shift 2 ;;
    --dry-run) DRY=1; shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "install-drivers: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$ROLE" in rt|gpu|all) ;; *) echo "install-drivers: --role is rt, gpu or all (got '$ROLE')" >&2; exit 2 ;; esac

LIBFRANKA_TAG=0.9.2
FRANKA_ROS_TAG=0.10.1
LIBREALSENSE_TAG=v2.50.0
REALSENSE_ROS_TAG=2.3.2
# ROS 1 sources for what Debian lacks or ships as ROS 2's; their Noetic branches.
ROS1_SOURCES=(
  "https://github.com/ros/class_loader.git noetic-devel"
  "https://github.com/ros/pluginlib.git noetic-devel"
  "https://github.com/ros/xacro.git noetic-devel"
)
RT_SOURCES=(
  "https://github.com/ros-controls/realtime_tools.git noetic-devel"
  "https://github.com/ros-controls/control_msgs.git kinetic-devel"
  "https://github.com/ros-controls/control_toolbox.git noetic-devel"
  "https://github.com/ros-controls/ros_control.git noetic-devel"
  "https://github.com/ros-controls/ros_controllers.git noetic-devel"
  "https://github.com/frankaemika/franka_ros.git $FRANKA_ROS_TAG"
)
GPU_SOURCES=(
  "https://github.com/pal-robotics/ddynamic_reconfigure.git kinetic-devel"
  "https://github.com/IntelRealSense/realsense-ros.git $REALSENSE_ROS_TAG"
)
APT_COMMON=(git build-essential cmake libeigen3-dev libboost-all-dev libtinyxml2-dev libconsole-bridge-dev)
APT_RT=(linux-image-rt-amd64 libpoco-dev liburdf-dev)
APT_GPU=(libusb-1.0-0-dev libudev-dev libssl-dev libnodeletlib-dev libbondcpp-dev libdiagnostic-updater-dev)

say() { printf '[drivers] %s\n' "$*" >&2; }
# Every change goes through run: --dry-run prints the plan instead.
run() { if [ "$DRY" = 1 ]; then printf '  %s\n' "$*"; else "$@"; fi; }
as_root() { if [ "$(id -u)" -eq 0 ]; then run "$@"; else run sudo "$@"; fi; }
clone() {  # url ref dir
  if [ -d "$3/.git" ] && [ "$DRY" = 0 ]; then say "$3 present"; return; fi
  run git clone --depth 1 --recursive --branch "$2" "$1" "$3"
}
wants() { [ "$ROLE" = all ] || [ "$ROLE" = "$1" ]; }

say "role $ROLE, prefix $PREFIX$([ "$DRY" = 1 ] && echo ' (dry run: nothing is changed)')"
packages=("${APT_COMMON[@]}")
wants rt && packages+=("${APT_RT[@]}")
wants gpu && packages+=("${APT_GPU[@]}")
say "1. Debian packages"
as_root apt-get update -q
as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${packages[@]}"

SRC="$PREFIX/src"
run mkdir -p "$SRC" "$PREFIX/ws/src"
if wants rt; then
  say "2. libfranka $LIBFRANKA_TAG (the Panda's last), into $PREFIX"
  clone https://github.com/frankaemika/libfranka.git "$LIBFRANKA_TAG" "$SRC/libfranka"
  run cmake -S "$SRC/libfranka" -B "$SRC/libfranka/build" -DCMAKE_BUILD_TYPE=Release \
    -DBUILD_TESTS=OFF -DBUILD_EXAMPLES=OFF -DCMAKE_INSTALL_PREFIX="$PREFIX"
  run cmake --build "$SRC/libfranka/build" -j "$JOBS"
  run cmake --install "$SRC/libfranka/build"
  say "   real-time scheduling for the realtime group (libfranka's 1 kHz loop), then reboot into the rt kernel"
  as_root groupadd -f realtime
  as_root usermod -aG realtime "${SUDO_USER:-$(id -un)}"
  as_root sh -c "printf '@realtime - rtprio 99\n@realtime - priority 99\n@realtime - memlock 102400\n' > /etc/security/limits.d/99-fruitpack-realtime.conf"
fi
if wants gpu; then
  say "3. librealsense $LIBREALSENSE_TAG (the L515's last validated release), user-space USB backend (no kernel patch)"
  clone https://github.com/IntelRealSense/librealsense.git "$LIBREALSENSE_TAG" "$SRC/librealsense"
  run cmake -S "$SRC/librealsense" -B "$SRC/librealsense/build" -DCMAKE_BUILD_TYPE=Release \
    -DFORCE_RSUSB_BACKEND=ON -DBUILD_EXAMPLES=OFF -DBUILD_GRAPHICAL_EXAMPLES=OFF -DBUILD_WITH_TM2=OFF \
    -DCMAKE_INSTALL_PREFIX="$PREFIX"
  run cmake --build "$SRC/librealsense/build" -j "$JOBS"
  run cmake --install "$SRC/librealsense/build"
  as_root cp "$SRC/librealsense/config/99-realsense-libusb.rules" /etc/udev/rules.d/
  as_root udevadm control --reload-rules
fi

say "4. the ROS 1 overlay in $PREFIX/ws (ROS 1's pluginlib and class_loader first)"
sources=("${ROS1_SOURCES[@]}")
wants rt && sources+=("${RT_SOURCES[@]}")
wants gpu && sources+=("${GPU_SOURCES[@]}")
for entry in "${sources[@]}"; do
  read -r url ref <<< "$entry"
  clone "$url" "$ref" "$PREFIX/ws/src/$(basename "$url" .git)"
done
# franka_ros's Gazebo and example packages need what a driver machine does not: left out.
if wants rt; then
  for pkg in franka_gazebo franka_example_controllers; do
    run sh -c "[ ! -d '$PREFIX/ws/src/franka_ros/$pkg' ] || touch '$PREFIX/ws/src/franka_ros/$pkg/CATKIN_IGNORE'"
  done
fi
run catkin init --workspace "$PREFIX/ws"
run catkin config --workspace "$PREFIX/ws" --cmake-args -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PREFIX" -DCATKIN_ENABLE_TESTING=OFF
run catkin build --workspace "$PREFIX/ws" -j "$JOBS" --no-status

say "done: FRUITPACK_DRIVERS=$PREFIX/ws/devel make setup ROLE=$ROLE, then fruitpack check-hw-launch"
