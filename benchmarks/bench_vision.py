#!/usr/bin/env python3
"""Benchmark the WhyCon-style detector on rendered frames with known ground truth.

Measures, on random 1280 x 720 scenes of the thesis camera (K (57), D (58)) with 1-3
patterns of 20-200 px across (view angles up to 55 deg, blur 0.3-1 px, noise 1-4 grey
levels, a cluttered background):

- detection rate, centre error (pixels, RMS) and 3-D position error (% of the
  distance) by apparent size, for plain and 8-bit ID patterns, and the ID read rate;
- false positives on frames without patterns (clutter: rectangles, lines, filled
  discs, plain circles, ellipses, rings with a wrong ratio; and pure noise);
- time per frame of this detector (full frame and search window) against OpenCV's
  ``cv2.aruco.ArucoDetector`` (DICT_4X4_50 and DICT_APRILTAG_36h11) on the same scenes
  with markers of the same physical size in place of the WhyCon patterns
  (``generateImageMarker`` warped with ``warpPerspective`` to the projected corners;
  inside a marker the lens distortion is not applied, only at its corners).

The accuracy frames run in parallel worker processes; the timing runs in this process,
the detectors side by side on each frame. Writes the tables into docs/vision.md
(between the ``bench:begin`` / ``bench:end`` markers) and prints them.

Usage: ``python benchmarks/bench_vision.py [--frames 800] [--id-frames 400]
[--fp-frames 1000] [--timing-frames 100] [--workers N] [--seed 0] [--no-write]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from formation_follower.tools.docs import update_section  # noqa: E402
from formation_follower.vision import (  # noqa: E402
    SceneSpec,
    WhyconDetector,
    WhyconPattern,
    random_scene,
    render_scene,
    true_pixel,
    valid_ids,
)
from formation_follower.vision.render import match_truth  # noqa: E402

K = np.array([[652.245476, 0.0, 632.510830], [0.0, 736.408955, 356.789219], [0.0, 0.0, 1.0]])
D = np.array([-0.291999, 0.055179, 0.002330, -0.001738, 0.0])
W, H = 1280, 720
BINS = [(20, 30), (30, 50), (50, 100), (100, 400)]
ARUCO = {"ArUco DICT_4X4_50": cv2.aruco.DICT_4X4_50,
         "AprilTag DICT_APRILTAG_36h11": cv2.aruco.DICT_APRILTAG_36h11}


# ----------------------------------------------------------------- accuracy
def _accuracy_chunk(args):
    seed, frames, bits = args
    rng = np.random.default_rng(seed)
    if bits:
        pats = [WhyconPattern(id_bits=bits, id=i) for i in valid_ids(bits)]
    else:
        pats = [WhyconPattern()]
    det = WhyconDetector(K, D, W, H, 0.4, None, bits)
    keys = ("size_px", "found", "centre_err_px", "range_err", "id_ok")
    acc = {k: [] for k in keys}
    fp = 0
    for _ in range(frames):
        rng.shuffle(pats)
        sc = random_scene(rng, K, D, W, H, pats)
        img = render_scene(K, D, W, H, sc, rng)
        det.reset()
        r = match_truth(K, D, sc, det.detect(img))
        for k in keys:
            acc[k].append(getattr(r, k))
        fp += r.false_positives
    out = {k: np.concatenate(v) for k, v in acc.items()}
    out["fp"] = fp
    return out


def _fp_chunk(args):
    seed, frames = args
    rng = np.random.default_rng(seed)
    dets = [WhyconDetector(K, D, W, H, 0.4), WhyconDetector(K, D, W, H, 0.4, id_bits=8)]
    spec = SceneSpec(clutter=40)
    counts = [0, 0]
    for i in range(frames):
        sc = random_scene(rng, K, D, W, H, [WhyconPattern()], spec, n_markers=0)
        if i % 4 == 0:  # a quarter: pure noise on a flat grey
            sc.background[:] = rng.uniform(40.0, 200.0)
            sc.noise_std = float(rng.uniform(4.0, 16.0))
        img = render_scene(K, D, W, H, sc, rng)
        for j, d in enumerate(dets):
            d.reset()
            counts[j] += len(d.detect(img))
    return counts


def _split(seed, n, parts, extra=()):
    ss = np.random.SeedSequence(seed).spawn(parts)
    sizes = [n // parts + (1 if i < n % parts else 0) for i in range(parts)]
    return [(int(s.generate_state(1)[0]), k, *extra) for s, k in zip(ss, sizes, strict=True) if k]


def _merge(chunks):
    out = {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0] if k != "fp"}
    out["fp"] = sum(c["fp"] for c in chunks)
    return out


def _acc_rows(r, with_id):
    rows = []
    for lo, hi in [*BINS, (20, 400)]:
        sel = (r["size_px"] >= lo) & (r["size_px"] < hi)
        ok = sel & r["found"]
        n = int(sel.sum())
        if n == 0:
            continue
        rerr = r["range_err"][ok] * 100.0
        cerr = r["centre_err_px"][ok]
        row = [f"{lo}-{hi}" if (lo, hi) != (20, 400) else "all >= 20", str(n),
               f"{100.0 * ok.sum() / n:.2f}",
               f"{np.sqrt(np.mean(cerr ** 2)):.3f}", f"{np.quantile(cerr, 0.99):.3f}",
               f"{np.sqrt(np.mean(rerr ** 2)):.2f}", f"{np.quantile(rerr, 0.99):.2f}",
               f"{rerr.max():.2f}"]
        if with_id:
            row.append(f"{100.0 * r['id_ok'][ok].mean():.2f}")
        rows.append(row)
    return rows


# ------------------------------------------------------------------- timing
def _aruco_texture(dictionary, ident, white, black, paper):
    side = 240
    tag = cv2.aruco.generateImageMarker(dictionary, ident, side).astype(np.float32) / 255.0
    full = int(round(side * paper))
    tex = np.ones((full, full), np.float32)
    o = (full - side) // 2
    tex[o:o + side, o:o + side] = tag
    return black + (white - black) * tex


def render_aruco_scene(scene, dictionary, ids, noise_seed):
    """The scene with an ArUco / AprilTag marker (side = the WhyCon outer diameter, on
    the same white sheet) in place of each WhyCon pattern.

    Returns
    -------
    image : np.ndarray, shape (H, W), uint8
    centres : np.ndarray, shape (M, 2)
        Where the warp puts each marker's centre (the diagonals of its projected sheet
        corners), the ground truth of this rendering, pixels.
    """
    img = scene.background.astype(np.float32).copy()
    centres = np.zeros((len(scene.markers), 2))
    S2 = np.array([[2.0, 0.0, 0.5], [0.0, 2.0, 0.5], [0.0, 0.0, 1.0]])
    order = np.argsort([-np.linalg.norm(m.centre - scene.p_c) for m in scene.markers])
    for j in order:
        m = scene.markers[j]
        p = m.pattern
        tex = _aruco_texture(dictionary, ids[j], m.white, m.black, max(p.paper, 1.0))
        T = tex.shape[0]
        e1, e2, _ = m.axes()
        h = p.half_extent
        corners_w = np.array([m.centre + h * (-e1 + e2), m.centre + h * (e1 + e2),
                              m.centre + h * (e1 - e2), m.centre + h * (-e1 - e2)])
        dst = true_pixel(K, D, scene.p_c, scene.R_w_cv, corners_w)
        centres[j] = _diag_centre(dst)
        src = np.array([[-0.5, -0.5], [T - 0.5, -0.5], [T - 0.5, T - 0.5], [-0.5, T - 0.5]])
        x0, y0 = np.floor(dst.min(axis=0)).astype(int) - 2
        x1, y1 = np.ceil(dst.max(axis=0)).astype(int) + 3
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, W), min(y1, H)
        Hm = cv2.getPerspectiveTransform(src.astype(np.float32),
                                         (dst - [x0, y0]).astype(np.float32))
        Hm2 = S2 @ Hm
        size2 = (2 * (x1 - x0), 2 * (y1 - y0))
        val = cv2.warpPerspective(tex, Hm2, size2, flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        alp = cv2.warpPerspective(np.ones_like(tex), Hm2, size2, flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        val = cv2.resize(val, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        alp = cv2.resize(alp, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        roi = img[y0:y1, x0:x1]
        roi *= 1.0 - alp
        roi += val
    if scene.blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), scene.blur_sigma, borderType=cv2.BORDER_REPLICATE)
    rng = np.random.default_rng(noise_seed)
    img = img + rng.normal(0.0, scene.noise_std, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8), centres


def _cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _diag_centre(c):
    """Intersection of the diagonals of a quadrilateral (4, 2): the image of a square's
    centre under the homography of its corners."""
    p, r = c[0], c[2] - c[0]
    q, s = c[1], c[3] - c[1]
    return p + _cross2(q - p, s) / _cross2(r, s) * r


def timing(frames, seed):
    rng = np.random.default_rng(seed)
    det = WhyconDetector(K, D, W, H, 0.4)
    arucos = {name: (cv2.aruco.getPredefinedDictionary(d),) for name, d in ARUCO.items()}
    arucos = {name: (dic, cv2.aruco.ArucoDetector(dic, cv2.aruco.DetectorParameters()))
              for name, (dic,) in arucos.items()}
    names = ["WhyCon-style (this), full frame", "WhyCon-style (this), search window",
             *arucos]
    ms = {n: [] for n in names}
    found = {n: [0, 0] for n in names}
    cerr = {n: [] for n in names}
    for k in range(frames + 3):
        sc = random_scene(rng, K, D, W, H, [WhyconPattern()])
        nseed = int(rng.integers(1 << 31))
        img = render_scene(K, D, W, H, sc, np.random.default_rng(nseed))
        uv = true_pixel(K, D, sc.p_c, sc.R_w_cv, np.array([m.centre for m in sc.markers]))
        sel = sc.size_px >= 20.0
        det.reset()
        t0 = time.perf_counter()
        dets = det.detect(img)
        t1 = time.perf_counter()
        dets2 = det.detect(img)  # second call: the windows around the first detections
        t2 = time.perf_counter()
        runs = {names[0]: (t1 - t0, [(d.u, d.v) for d in dets], uv),
                names[1]: (t2 - t1, [(d.u, d.v) for d in dets2], uv)}
        for name, (dic, adet) in arucos.items():
            ids = list(range(len(sc.markers)))
            aimg, truth = render_aruco_scene(sc, dic, ids, nseed)
            t0 = time.perf_counter()
            corners, got, _ = adet.detectMarkers(aimg)
            t1 = time.perf_counter()
            cen = [None] * len(sc.markers)
            if got is not None:
                for c, i in zip(corners, got.ravel(), strict=True):
                    if 0 <= i < len(cen):
                        cen[i] = tuple(_diag_centre(c.reshape(4, 2).astype(float)))
            runs[name] = (t1 - t0, cen, truth)
        if k < 3:  # warm-up
            continue
        for name, (dt, res, tru) in runs.items():
            ms[name].append(1000.0 * dt)
            for j in np.flatnonzero(sel):
                found[name][1] += 1
                if name.startswith("WhyCon"):
                    e = min((np.hypot(u - tru[j, 0], v - tru[j, 1]) for u, v in res),
                            default=np.inf)
                    hit = e < max(3.0, 0.25 * sc.size_px[j])
                else:
                    hit = res[j] is not None
                    e = np.hypot(res[j][0] - tru[j, 0], res[j][1] - tru[j, 1]) if hit else 0
                if hit:
                    found[name][0] += 1
                    cerr[name].append(e)
    rows = []
    for n in names:
        med = statistics.median(ms[n])
        rate = 100.0 * found[n][0] / max(found[n][1], 1)
        rms = float(np.sqrt(np.mean(np.square(cerr[n])))) if cerr[n] else float("nan")
        rows.append([n, f"{med:.2f}", f"{1000.0 / med:.0f}", f"{np.mean(ms[n]):.2f}",
                     f"{rate:.1f}", f"{rms:.2f}"])
    return rows


# ------------------------------------------------------------------- output
def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=800, help="frames of plain patterns")
    ap.add_argument("--id-frames", type=int, default=400, help="frames of 8-bit ID patterns")
    ap.add_argument("--fp-frames", type=int, default=1000, help="frames without patterns")
    ap.add_argument("--timing-frames", type=int, default=100)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-write", action="store_true", help="do not update docs/vision.md")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    w = max(1, a.workers)
    with ProcessPoolExecutor(max_workers=w) as ex:
        plain = ex.map(_accuracy_chunk, _split(a.seed, a.frames, 4 * w, (0,)))
        ided = ex.map(_accuracy_chunk, _split(a.seed + 1, a.id_frames, 4 * w, (8,)))
        fps = ex.map(_fp_chunk, _split(a.seed + 2, a.fp_frames, 4 * w))
        plain, ided, fps = _merge(list(plain)), _merge(list(ided)), list(fps)
    t_acc = time.perf_counter() - t_start
    trows = timing(a.timing_frames, a.seed + 3)
    t_all = time.perf_counter() - t_start

    head = ["size px", "patterns", "detected %", "centre RMS px", "centre p99 px",
            "3-D err RMS %", "3-D err p99 %", "3-D err max %"]
    fp_plain = sum(c[0] for c in fps)
    fp_id = sum(c[1] for c in fps)
    text = "\n".join([
        f"Measured by `benchmarks/bench_vision.py --frames {a.frames} --id-frames "
        f"{a.id_frames} --fp-frames {a.fp_frames} --timing-frames {a.timing_frames} "
        f"--seed {a.seed}` ({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, OpenCV {cv2.__version__}, numpy {np.__version__}; "
        f"{t_all:.0f} s).",
        "",
        f"Plain patterns ({a.frames} frames; {int(plain['fp'])} detections matched to no "
        "pattern):",
        "",
        _table(head, _acc_rows(plain, False)),
        "",
        f"8-bit ID patterns ({a.id_frames} frames, the 30 valid IDs; "
        f"{int(ided['fp'])} unmatched detections; id % = correct ID among the detected):",
        "",
        _table([*head, "id %"], _acc_rows(ided, True)),
        "",
        f"Frames without patterns: {a.fp_frames} (a quarter pure noise, std 4-16, the rest "
        f"up to 40 distractor shapes): {fp_plain} false detections by the plain detector, "
        f"{fp_id} by the ID detector.",
        "",
        f"Time per 1280 x 720 frame, the same {a.timing_frames} scenes for every detector "
        "(one process, side by side; detected % and centre RMS over the markers >= 20 px; "
        "the ArUco centre is the intersection of the diagonals of its corners):",
        "",
        _table(["detector", "median ms", "fps (median)", "mean ms", "detected %",
                "centre RMS px"], trows),
    ])
    print(text)
    print(f"\n(accuracy {t_acc:.0f} s on {w} workers, total {t_all:.0f} s)")
    if not a.no_write:
        doc = ROOT / "docs" / "research" / "vision.md"
        s = doc.read_text()
        b, e = "<!-- bench:begin -->", "<!-- bench:end -->"
        if b not in s or e not in s:
            raise SystemExit(f"{doc}: markers {b} / {e} missing")
        s = s[: s.index(b) + len(b)] + "\n" + text + "\n" + s[s.index(e):]
        doc.write_text(s)
        update_section(ROOT / "docs" / "research" / "results.md", "vision", text,
                       "## 8. Vision: detector benchmark (`benchmarks/bench_vision.py`)")
        print(f"wrote {doc} and docs/research/results.md")


if __name__ == "__main__":
    main()
