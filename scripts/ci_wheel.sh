#!/usr/bin/env bash
# CI, the pip user's path: build the wheel, install it alone into a fresh virtual
# environment (`pip install dist/formation_follower-*.whl`, nothing else), and run there,
# from an empty folder: formation-params, formation-sim on the default scenario
# (lockstep), and mpc_tracker until its first odometry message, stopped with SIGINT.
# Called by scripts/test.sh; PYTHON (default python3) builds the wheel and the venv.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/ci_lib.sh
source "$ROOT/scripts/ci_lib.sh"
PY="${PYTHON:-python3}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ff-ci-wheel.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
t0=$SECONDS
say() { echo "[ci_wheel $(( SECONDS - t0 )) s] $*"; }

ff_copy_tree "$tmp/src"
ff_quiet "$tmp/wheel.log" "$PY" -m pip wheel --no-deps -w "$tmp/dist" "$tmp/src"
wheel="$(ls "$tmp"/dist/formation_follower-*.whl)"
say "built $(basename "$wheel")"
# The wheel's dependencies at the pins of requirements.txt, as wheels (empy comes as an
# sdist) in a wheelhouse outside the clone (pip's own cache does not keep downloads here):
# made when the pins or setup.py change, then installed from there with no index, so
# that only what the wheel declares reaches the fresh venv. No byte-compiling: the
# install is what costs here (about 135 distributions).
WH="${FF_WHEELHOUSE:-${XDG_CACHE_HOME:-$HOME/.cache}/formation_follower/wheelhouse}"
stamp="$(cat "$ROOT/requirements.txt" "$ROOT/setup.py" | sha256sum | cut -c1-16)"
if [ "$(cat "$WH/.stamp" 2>/dev/null)" != "$stamp" ]; then
  mkdir -p "$WH"
  ff_quiet "$tmp/download.log" "$PY" -m pip wheel -w "$WH" "$wheel" -r "$ROOT/requirements.txt"
  rm -f "$WH"/formation_follower-*.whl
  echo "$stamp" > "$WH/.stamp"
  say "wheelhouse $WH filled"
fi
ff_quiet "$tmp/venv.log" "$PY" -m venv "$tmp/venv"
ff_quiet "$tmp/install.log" "$tmp/venv/bin/python" -m pip install --no-index --no-compile \
  --find-links "$WH" -c "$ROOT/requirements.txt" "$wheel"
bin="$tmp/venv/bin"
say "pip install $(basename "$wheel") into a fresh venv: $("$bin/python" -m pip list 2>/dev/null | tail -n +3 | wc -l) distributions"

# Only the fresh venv: no source tree on the path, no other venv, no ROS prefix.
unset PYTHONPATH VIRTUAL_ENV AMENT_PREFIX_PATH
export PATH="$bin:/usr/bin:/bin"
mkdir "$tmp/run"
cd "$tmp/run"
if ! where="$("$bin/python" -c 'import formation_follower; print(formation_follower.__file__)')"; then
  # seen once (2026-12-17), not reproduced: keep what pip said for the next time
  # pip's warnings and its last words, then what it installed into site-packages (the
  # package and its dist-info; not the ../../../bin, lib, share files listed first)
  echo "formation_follower does not import from the fresh venv; pip install said:" >&2
  { grep -iE 'warning|error' "$tmp/install.log" || true; tail -n 3 "$tmp/install.log"; } >&2
  echo "pip show -f formation_follower (site-packages files):" >&2
  "$bin/python" -m pip show -f formation_follower 2>&1 | grep -v '^  \.\./' | head -n 40 >&2 \
    || true
  exit 1
fi
case "$where" in "$tmp/venv/"*) ;; *) echo "formation_follower imported from $where" >&2; exit 1;; esac

# As a user in a clone runs them (README), with the installed console scripts.
cd "$tmp/src"
ff_quiet "$tmp/params.log" "$bin/formation-params" config/thesis_fig34.yaml
say "formation-params config/thesis_fig34.yaml: $(wc -l < "$tmp/params.log") lines"
ff_quiet "$tmp/sim.log" "$bin/formation-sim" config/scenarios/default.yaml --out "$tmp/out"
for f in metrics.json log.npz trajectories.png; do
  [ -s "$tmp/out/$f" ] || { echo "formation-sim wrote no $tmp/out/$f" >&2; cat "$tmp/sim.log" >&2; exit 1; }
done
say "formation-sim config/scenarios/default.yaml: $(tail -n 1 "$tmp/sim.log" | cut -c1-90)"
# A node with a parameter file of the installed share/ folder.
cd "$tmp/run"
share="$tmp/venv/share/formation_follower"
"$bin/python" "$ROOT/scripts/ci_node_check.py" --topic /uav1/odometry \
  --type nav_msgs/msg/Odometry --frame-id "ci_world_$$" -- "$bin/mpc_tracker" --ros-args \
  --params-file "$share/config/mixing.yaml" -r __ns:=/uav1 -p "world_frame:=ci_world_$$"
say "ok: the wheel alone runs the tools and a node"
