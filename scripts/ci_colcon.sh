#!/usr/bin/env bash
# CI, the colcon user's path: `colcon build` of this package in a temporary workspace
# against the active virtual environment (colcon-common-extensions from
# requirements-test.txt; the ROS 2 wheels stand in for /opt/ros/jazzy), then, as
# `ros2 run formation_follower mpc_tracker` would after `source install/setup.bash`:
# the executable from install/formation_follower/lib/formation_follower/ with a parameter
# file of the installed share/formation_follower/config/, until its first odometry
# message, stopped with SIGINT. Also: the package is found as ros.ament_python (an
# invalid maintainer e-mail would make colcon build it as a plain Python package), the
# launch file and configs are installed, formation-params finds configs by name there.
# Called by scripts/test.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/ci_lib.sh
source "$ROOT/scripts/ci_lib.sh"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ff-ci-colcon.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
t0=$SECONDS
say() { echo "[ci_colcon $(( SECONDS - t0 )) s] $*"; }
command -v colcon >/dev/null || { echo "colcon not found (requirements-test.txt)" >&2; exit 1; }
unset PYTHONPATH AMENT_PREFIX_PATH

ws="$tmp/ws"
ff_copy_tree "$ws/src/formation_follower"
cd "$ws"
kind="$(colcon list 2>/dev/null | awk '$1 == "formation_follower" {print $3}')"
[ "$kind" = "(ros.ament_python)" ] || { echo "colcon list: formation_follower is ${kind:-missing}, expected (ros.ament_python)" >&2; exit 1; }
ff_quiet "$tmp/build.log" colcon build --event-handlers console_direct-
say "colcon build: $(grep -c . "$tmp/build.log") lines of output, $(tail -n 1 "$tmp/build.log")"

prefix="$ws/install/formation_follower"
for f in lib/formation_follower/mpc_tracker lib/formation_follower/formation-params \
         share/formation_follower/package.xml share/formation_follower/launch/formation.launch.py \
         share/formation_follower/config/mixing.yaml share/formation_follower/config/scenarios/default.yaml \
         share/ament_index/resource_index/packages/formation_follower; do
  [ -e "$prefix/$f" ] || { echo "colcon build did not install $prefix/$f" >&2; exit 1; }
done

reqs="$(cat "$prefix"/lib/python3*/site-packages/formation_follower-*.egg-info/requires.txt)"
case "$reqs" in *ros-jazzy*|*opencv*) echo "the colcon install requires pip distributions: $reqs" >&2; exit 1;; esac

# What `ros2 run` needs: the workspace sourced (PYTHONPATH, AMENT_PREFIX_PATH).
set +u
# shellcheck disable=SC1091
source "$ws/install/setup.bash"
set -u
case ":${AMENT_PREFIX_PATH:-}:" in *":$prefix:"*) ;; *)
  echo "install/setup.bash did not put $prefix on AMENT_PREFIX_PATH (${AMENT_PREFIX_PATH:-unset})" >&2; exit 1;; esac
mkdir "$tmp/run"
cd "$tmp/run"
where="$(python -c 'import formation_follower; print(formation_follower.__file__)')"
case "$where" in "$ws/install/"*) ;; *) echo "formation_follower imported from $where, not the workspace" >&2; exit 1;; esac
ff_quiet "$tmp/params.log" "$prefix/lib/formation_follower/formation-params" \
  "$prefix/share/formation_follower/config/mixing.yaml"
say "formation-params (installed) on share/formation_follower/config/mixing.yaml: $(wc -l < "$tmp/params.log") lines"
python "$ROOT/scripts/ci_node_check.py" --topic /uav1/odometry \
  --type nav_msgs/msg/Odometry --frame-id "ci_world_$$" -- \
  "$prefix/lib/formation_follower/mpc_tracker" --ros-args \
  --params-file "$prefix/share/formation_follower/config/mixing.yaml" -r __ns:=/uav1 \
  -p "world_frame:=ci_world_$$"
say "ok: the colcon install runs a node"
