# Shared by scripts/ci_wheel.sh and scripts/ci_colcon.sh (sourced, not run).

# ff_copy_tree DEST: the repository's files (tracked and new, not ignored; not the ones
# deleted in the work tree) copied to DEST, as a fresh clone would have them.
ff_copy_tree() {
  mkdir -p "$1"
  git -C "$ROOT" ls-files -z --cached --others --exclude-standard \
    | while IFS= read -r -d '' f; do [ -e "$ROOT/$f" ] && printf '%s\0' "$f"; done \
    | (cd "$ROOT" && xargs -0 cp --parents -t "$1")
}

# ff_quiet LOG CMD...: run CMD with its output in LOG; print LOG only when CMD fails.
ff_quiet() {
  local log="$1"; shift
  if ! "$@" >"$log" 2>&1; then
    echo "failed: $*" >&2; tail -n 40 "$log" >&2; return 1
  fi
}

# A domain of this run's own (1..100), on localhost only, unless the caller chose one.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((1 + $$ % 100))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
