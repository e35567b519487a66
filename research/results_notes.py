"""The parts of an existing ``results.md`` that ``research/make_results.py`` keeps on a rerun:
the hand-written block between the markers (section 6) and everything after it (section 7 on).
"""

from __future__ import annotations

from pathlib import Path

BEGIN_NOTES = "<!-- hand-written: begin (make_results.py keeps this block as it is) -->"
END_NOTES = "<!-- hand-written: end -->"
DEFAULT_NOTES = """\
### Notes (hand-written, kept across reruns)

- Every number here comes from the lockstep simulator: the same core, tracker, camera
  and target objects as the ROS nodes, on the nodes' timer schedule, without DDS. The
  `ros` mode reproduces lockstep trajectories exactly, so these figures also describe
  the real nodes in simulated time; they say nothing about Gazebo or real flights.
- The tracker is the point-mass MPC stand-in with the `medium` constraint set, the
  target is the thesis's test run (0.8 m/s, 40 s out, a 10 s pause at (32, 0), back),
  the detections are perfect (no noise, no drops) unless a scenario says otherwise.
- `setpoint_jerk_rms` is the RMS second difference of the relative setpoint per 25 Hz
  tick. The original and exact laws send a velocity-derived setpoint of (26)-(27), the
  mixing law a relative move of (49); the figure compares how much the command
  wiggles, not the same physical quantity of the three laws.
- `formation_error_rms` is taken against the *initial* neighbour distance a of the
  scenario; `formation_error_last20` is the same over the last 20 s (40-60 s: the
  pause and the way back), where the start-up transient is over.
- A collision here is `min_separation` below 1 m between the centres of two point
  masses: the simulator has no bodies, so UAVs pass through each other and the run
  goes on. No law has a repulsion term: two UAVs that meet with the same inputs stay
  together. At N = 4 this is structural, opposite UAVs (1 and 3, 2 and 4) have the
  same two neighbours, so once they coincide they get identical inputs; a
  `min_separation` of 1e-11 m or so is such a merge, not a rounding artefact.
- Why the baseline (every UAV alone) can collide: with no formation term every
  follower wants the same place relative to the target, and once the target moves
  that is behind it for all of them, so they converge on one spot.
- Results are deterministic for a given tree (seed 0, no noise) but not smooth in N
  or in the options: near a fold of the ring a small change (one more UAV, another
  rule) can flip a run between holding and colliding, so read the tables as
  "collides at these sizes", not as a trend to interpolate.
"""

def keep_notes(path: Path) -> str:
    """The hand-written block of an existing results.md (markers included)."""
    if path.exists():
        text = path.read_text(encoding="utf-8")
        a, b = text.find(BEGIN_NOTES), text.find(END_NOTES)
        if 0 <= a < b:
            return text[a:b + len(END_NOTES)]
    return f"{BEGIN_NOTES}\n{DEFAULT_NOTES}{END_NOTES}"


def keep_tail(path: Path) -> str:
    """Everything of an existing results.md after the hand-written block: the sections
    this script does not own (7 on, written by the benchmark scripts and by hand)."""
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    at = text.find(END_NOTES)
    rest = text[at + len(END_NOTES):].strip("\n") if at >= 0 else ""
    return f"\n{rest}\n" if rest else ""
