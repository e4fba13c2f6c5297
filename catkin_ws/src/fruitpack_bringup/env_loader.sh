#!/usr/bin/env bash
# roslaunch's env-loader for fruitpack's machines: the repository's environment, then the node.
# The repository sits at the same path on every machine (two_machines.launch).
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"
root="${FRUITPACK_ROOT:-$(cd "$here/../../.." && pwd)}"
# shellcheck disable=SC1091
source "$root/env.sh"
exec "$@"
