"""The numbers and texts of docs/research/results.md sections 1-5 (``make_results.py``):
number formatting, markdown tables, row selection and the answers computed from the rows.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from results_study import (
    CHOICE_LAWS,
    COLLISION,
    DEFAULT_IDEAL,
    DEFAULT_YAW,
    IDEAL_TARGETS,
    LARGE_N,
    LAST20,
    LAWS,
    YAW_RULES,
)


def fmt(value: Any) -> str:
    """A number to 3 significant digits (integers >= 1000 without an exponent)."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, Mapping):
        items = [f"{k} {v}" for k, v in sorted(value.items()) if v]
        return ", ".join(items) if items else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "-"
        if value == 0.0:
            return "0"
        if abs(value) >= 1000.0:
            digits = 3 - int(math.floor(math.log10(abs(value)))) - 1
            return str(int(round(value, digits)))
        return f"{value:.3g}"
    return str(value)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub markdown table."""
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(c if isinstance(c, str) else fmt(c) for c in row) + " |")
    return "\n".join(lines)


def num(value: Any) -> float:
    """A metric as a float (None -> NaN)."""
    return float(value) if isinstance(value, (int, float)) else math.nan


def ratio_words(a: float, b: float) -> str:
    """'3.2 x' style factor of b over a, or the difference when a is about zero."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return "n/a"
    if abs(a) > 1e-9:
        return f"{b / a:.3g} x"
    return f"{b - a:+.3g}"


def nlist(ns: Sequence[int]) -> str:
    return ", ".join(str(n) for n in ns) if ns else "none"


def by(rows: Iterable[Mapping[str, Any]], **match: Any) -> list[Mapping[str, Any]]:
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def one(rows: Iterable[Mapping[str, Any]], **match: Any) -> Mapping[str, Any]:
    found = by(rows, **match)
    if len(found) != 1:
        raise KeyError(f"{match}: {len(found)} rows")
    return found[0]


def best_law(rows: Sequence[Mapping[str, Any]], n: int, key: str, lowest: bool = True) -> str:
    cands = [(num(r[key]), r["law"]) for r in by(rows, N=n) if math.isfinite(num(r[key]))]
    if not cands:
        return "none"
    return (min if lowest else max)(cands)[1]


def section_smoothness(sweep: Sequence[Mapping[str, Any]], ns: Sequence[int],
                       scen: Mapping[str, Mapping[str, Any]]) -> str:
    key = "setpoint_jerk_rms"
    first = ns[0]
    at_first = by(sweep, N=first)
    winner = best_law(sweep, first, key)
    wins = {law: [n for n in ns if best_law(sweep, n, key) == law] for law in LAWS}
    vals = ", ".join(f"{r['law']} {fmt(r[key])} m" for r in at_first)
    fin = [num(r[key]) for r in at_first if math.isfinite(num(r[key]))]
    spread = (f"; the roughest is {max(fin) / min(fin):.3g} times as rough"
              if fin and min(fin) > 0 else "")
    lines = [
        f"- The smoothest law by `{key}` at N = {first} is **{winner}** ({vals}{spread}).",
        "- Smoothest per size: " + "; ".join(
            f"{law} at N = {nlist(w)}" for law, w in wins.items() if w) + ".",
    ]
    pick = [s for s in ("fig11_original", "fig13_exact", "fig37_mixing") if s in scen]
    if pick:
        lines.append("- In the thesis scenarios: " + ", ".join(
            f"{s} ({scen[s]['law']}) {fmt(scen[s][key])} m" for s in pick) + ".")
    worst = max(ns, key=lambda n: max(num(r[key]) for r in by(sweep, N=n)))
    lines.append(f"- The roughest command of the sweep is at N = {worst}: " + ", ".join(
        f"{r['law']} {fmt(r[key])} m" for r in by(sweep, N=worst)) + ".")
    return "\n".join(lines)


def section_shape(sweep: Sequence[Mapping[str, Any]], ns: Sequence[int],
                  scen: Mapping[str, Mapping[str, Any]]) -> str:
    key = "formation_error_rms"
    first = ns[0]
    winner = best_law(sweep, first, key)
    wins = {law: [n for n in ns if best_law(sweep, n, key) == law] for law in LAWS}
    lines = [
        f"- At N = {first} the law that keeps the shape best (lowest `{key}`) is "
        f"**{winner}**: " + ", ".join(f"{r['law']} {fmt(r[key])} m (last 20 s "
                                      f"{fmt(r[LAST20])} m)" for r in by(sweep, N=first)) + ".",
        "- Best shape per size: " + "; ".join(
            f"{law} at N = {nlist(w)}" for law, w in wins.items() if w) + ".",
    ]
    safe_best = []
    for n in ns:
        ok = [r for r in by(sweep, N=n) if num(r["min_separation"]) >= COLLISION
              and math.isfinite(num(r[key]))]
        safe_best.append(f"N = {n}: " + (min(ok, key=lambda r: num(r[key]))["law"] if ok
                                         else "none (every law collides)"))
    lines.append("- `formation_error_rms` only looks at ring neighbours, so a folded ring can "
                 "score well while non-neighbours collide. Best shape among the runs without a "
                 f"collision (min_separation >= {COLLISION:g} m): " + "; ".join(safe_best) + ".")
    for law in LAWS:
        rs = by(sweep, law=law)
        lines.append(f"- {law}: `{key}` from {fmt(rs[0][key])} m at N = {rs[0]['N']} to "
                     f"{fmt(rs[-1][key])} m at N = {rs[-1]['N']}; the ring collides "
                     f"(min_separation < {COLLISION:g} m) at N = "
                     f"{nlist([r['N'] for r in rs if num(r['min_separation']) < COLLISION])}.")
    mix = [s for s in ("fig37_mixing", "fig38_mixing", "fig39_mixing") if s in scen]
    if mix:
        lines.append("- The formation weight w of the mixing law (figs. 37-39): " + ", ".join(
            f"w = {fmt(scen[s]['w'])}: {fmt(scen[s][key])} m" for s in mix) + ".")
    return "\n".join(lines)


def section_baseline(scen: Mapping[str, Mapping[str, Any]]) -> str:
    if "baseline_alone" not in scen or "fig37_mixing" not in scen:
        return "- (the baseline or fig37_mixing did not run)"
    b, f = scen["baseline_alone"], scen["fig37_mixing"]
    keys = ("formation_error_rms", LAST20, "min_separation", "centroid_error_rms",
            "target_visible_all", "pixel_error_rms", "setpoint_jerk_rms")
    rows = [(k, f[k], b[k], ratio_words(num(f[k]), num(b[k]))) for k in keys]
    fe_f, fe_b = num(f["formation_error_rms"]), num(b["formation_error_rms"])
    ms_f, ms_b = num(f["min_separation"]), num(b["min_separation"])
    ce_f, ce_b = num(f["centroid_error_rms"]), num(b["centroid_error_rms"])
    verdict = []
    if fe_b > fe_f:
        verdict.append(f"the shape: `formation_error_rms` {fmt(fe_f)} -> {fmt(fe_b)} m")
    if ms_b < ms_f:
        verdict.append(f"spacing: `min_separation` {fmt(ms_f)} -> {fmt(ms_b)} m"
                       + (" (a collision)" if ms_b < COLLISION else ""))
    if ce_b > ce_f:
        verdict.append(f"centring: `centroid_error_rms` {fmt(ce_f)} -> {fmt(ce_b)} m")
    lost = "; ".join(verdict) if verdict else "nothing measurable here"
    text = (
        "Same law and gains as fig37_mixing (mixing, w = 0, beta 1.5), but every follower "
        "is told `formationSize: 1`: no neighbour terms, no shared velocity.\n\n"
        + table(("metric", "formation (fig37_mixing)", "alone (baseline_alone)",
                 "alone / formation"), rows)
        + f"\n\n- Flying alone loses {lost}."
    )
    gain = []
    for k, lowest in (("target_visible_all", False), ("pixel_error_rms", True),
                      ("setpoint_jerk_rms", True)):
        vf, vb = num(f[k]), num(b[k])
        if math.isfinite(vf) and math.isfinite(vb) and ((vb < vf) if lowest else (vb > vf)):
            gain.append(f"`{k}` {fmt(vf)} -> {fmt(vb)}")
    if gain:
        text += " It does better at " + ", ".join(gain) + " (nothing pulls it off the target)."
    return text


def choice_stats(rows: Sequence[Mapping[str, Any]], law: str, yaw: str, ideal: str,
                 large: int) -> dict[str, Any]:
    rs = by(rows, law=law, yaw=yaw, ideal=ideal)
    big = [r for r in rs if r["N"] >= large]
    fe = [num(r["formation_error_rms"]) for r in big]
    fe20 = [num(r[LAST20]) for r in big]
    return {
        "law": law, "yaw": yaw, "ideal": ideal,
        "collide_N": [r["N"] for r in rs if num(r["min_separation"]) < COLLISION],
        "min_sep": min((num(r["min_separation"]) for r in rs), default=math.nan),
        "min_sep_large": min((num(r["min_separation"]) for r in big), default=math.nan),
        "fe_large": sum(fe) / len(fe) if fe else math.nan,
        "fe20_large": sum(fe20) / len(fe20) if fe20 else math.nan,
        "vis_large": (sum(num(r["target_visible_all"]) for r in big) / len(big)
                      if big else math.nan),
        "n_large": len(big),
    }


def section_ring(rows: Sequence[Mapping[str, Any]], ns: Sequence[int]) -> str:
    large = LARGE_N if max(ns) >= LARGE_N else max(ns)
    big_ns = [n for n in ns if n >= large]
    lines = [f"Averages over N = {nlist(big_ns)} (\"large N\"); a choice holds the ring when "
             f"no two UAVs come closer than {COLLISION:g} m and the neighbour distances stay "
             "near a.", ""]
    hdr = ("law", "yaw rule", "ideal target", f"mean formation_error_rms, N >= {large} [m]",
           f"mean {LAST20}, N >= {large} [m]", f"smallest min_separation, N >= {large} [m]",
           f"mean target_visible_all, N >= {large}")
    body, verdicts = [], []
    for law in CHOICE_LAWS:
        stats = [choice_stats(rows, law, y, i, large) for i in IDEAL_TARGETS for y in YAW_RULES]
        for s in stats:
            body.append((law, s["yaw"], s["ideal"], s["fe_large"], s["fe20_large"],
                         s["min_sep_large"], s["vis_large"]))
        safe = [s for s in stats if s["min_sep_large"] >= COLLISION]
        pool = safe or stats
        best = min(pool, key=lambda s: (s["fe_large"] if math.isfinite(s["fe_large"])
                                        else math.inf))
        dflt = next(s for s in stats if s["yaw"] == DEFAULT_YAW and s["ideal"] == DEFAULT_IDEAL)
        v = (f"- **{law}**: the best ring for N >= {large} is yaw rule **{best['yaw']}** with "
             f"ideal target **{best['ideal']}**: mean `formation_error_rms` "
             f"{fmt(best['fe_large'])} m, smallest `min_separation` "
             f"{fmt(best['min_sep_large'])} m")
        v += (f" ({len(safe)} of {len(stats)} choices stay collision-free at N >= {large})."
              if safe else " - but every choice collides at some N >= "
              f"{large}, so this is only the least bad one.")
        v += (f" The printed rule (yaw {DEFAULT_YAW}, ideal {DEFAULT_IDEAL}) gives "
              f"{fmt(dflt['fe_large'])} m and {fmt(dflt['min_sep_large'])} m.")
        verdicts.append(v)
        for y in YAW_RULES:
            a = next(s for s in stats if s["yaw"] == y and s["ideal"] == IDEAL_TARGETS[0])
            b = next(s for s in stats if s["yaw"] == y and s["ideal"] == IDEAL_TARGETS[1])
            if math.isfinite(a["fe_large"]) and math.isfinite(b["fe_large"]):
                better = IDEAL_TARGETS[1] if b["fe_large"] < a["fe_large"] else IDEAL_TARGETS[0]
                verdicts.append(
                    f"  - {law}, yaw {y}: ideal target {better} keeps the ring closer "
                    f"({IDEAL_TARGETS[0]} {fmt(a['fe_large'])} m vs {IDEAL_TARGETS[1]} "
                    f"{fmt(b['fe_large'])} m)."
                )
    return "\n".join(lines) + "\n" + table(hdr, body) + "\n\n" + "\n".join(verdicts)


def section_collisions(rows: Sequence[Mapping[str, Any]], sweep: Sequence[Mapping[str, Any]],
                       ns: Sequence[int], sweep_ns: Sequence[int]) -> str:
    body = []
    for law in CHOICE_LAWS:
        for i in IDEAL_TARGETS:
            for y in YAW_RULES:
                s = choice_stats(rows, law, y, i, LARGE_N)
                n_runs = len(by(rows, law=law, yaw=y, ideal=i))
                body.append((law, y, i, f"{len(s['collide_N'])} of {n_runs}",
                             nlist(s["collide_N"]), s["min_sep"]))
    for law in LAWS:
        rs = by(sweep, law=law)
        if law in CHOICE_LAWS or not rs:
            continue
        cn = [r["N"] for r in rs if num(r["min_separation"]) < COLLISION]
        body.append((law, DEFAULT_YAW, "(pixel error)", f"{len(cn)} of {len(rs)}", nlist(cn),
                     min(num(r["min_separation"]) for r in rs)))
    free = [(r[0], r[1], r[2]) for r in body if r[3].startswith("0 of")]
    text = (f"Sizes N in {nlist(list(ns))} with `min_separation` below {COLLISION:g} m "
            f"(the original law only at the sweep's sizes, {nlist(sweep_ns)}):\n\n")
    text += table(("law", "yaw rule", "ideal target", "sizes colliding", "N colliding",
                   "smallest min_separation [m]"), body)
    text += "\n\n- Collision-free at every size: " + (
        "; ".join(f"{law} with yaw {y}, ideal {i}" for law, y, i in free) if free else "none"
    ) + "."
    return text


def sanity(all_rows: Sequence[Mapping[str, Any]]) -> str:
    """Flags for results that look physically wrong (a law that never moves, ...)."""
    flags = []
    for r in all_rows:
        name = r.get("name", "?")
        tt, ct = num(r.get("target_travel")), num(r.get("centroid_travel"))
        if math.isfinite(tt) and tt > 1.0 and not ct > 0.5 * tt:
            flags.append(f"{name}: the formation centre travelled {fmt(ct)} m while the "
                         f"target travelled {fmt(tt)} m")
        if num(r.get("target_visible_any")) < 0.5:
            flags.append(f"{name}: the target is seen by some UAV only "
                         f"{fmt(r['target_visible_any'])} of the time")
        if num(r.get("max_speed")) > 15.0:
            flags.append(f"{name}: a UAV reaches {fmt(r['max_speed'])} m/s")
    seen, out = set(), []
    for f in flags:
        if f not in seen:
            seen.add(f)
            out.append(f"- {f}")
    return "\n".join(out) if out else ("- No run has a formation centre that travels less "
                                       "than half the target's path, loses the target more "
                                       "than half the time, or exceeds 15 m/s.")
