"""The run plots (sim.analysis.plots) on small hand-built logs: files and drawn data."""

import math

import numpy as np
import pytest
from matplotlib.image import imread

from formation_follower.sim.analysis.metrics import RunLog
from formation_follower.sim.analysis.plots import (
    PLOT_NAMES,
    build_figures,
    comparison_series,
    formation_centre,
    neighbour_distances,
    plot_comparison,
    write_plots,
)

KILL_TICK = 30  # uav3 (index 2) is not live from this tick on


def square_log(T=50, kill=True):
    """4 UAVs on a wobbling square of side ~6 m moving along +x; uav3 killed at KILL_TICK."""
    log = RunLog.empty(T, 4, side=6.0)
    rng = np.random.default_rng(7)
    k = np.arange(T, dtype=float)
    corners = np.array([[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0]])
    log.positions[..., :2] = corners[None] + rng.normal(0.0, 0.3, (T, 4, 2))
    log.positions[..., 0] += 0.1 * k[:, None]
    log.positions[..., 2] = 7.0 + rng.normal(0.0, 0.1, (T, 4))
    log.target[:] = np.stack([0.1 * k, 0.2 * np.sin(k / 5.0), np.full(T, 3.0)], axis=1)
    if kill:
        log.alive[KILL_TICK:, 2] = False
    log.detected[:] = rng.random((T, 4)) < 0.7
    log.pixel_error[log.detected] = rng.normal(0.0, 40.0, (int(log.detected.sum()), 2))
    log.setpoint[:] = rng.normal(0.0, 1.0, (T, 4, 3))
    log.setpoint[5:8, 0] = np.nan  # uav1 sent nothing on ticks 5..7
    return log


def line(fig, gid, ax=0):
    found = [ln for ln in fig.axes[ax].get_lines() if ln.get_gid() == gid]
    assert len(found) == 1, f"{gid!r}: {len(found)} lines"
    return found[0]


def gids(fig, ax=0):
    return [ln.get_gid() for ln in fig.axes[ax].get_lines()]


def texts(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_write_plots_valid_pngs(tmp_path):
    log = square_log()
    paths = write_plots(log, tmp_path / "out", title="square.yaml, law mixing")
    assert tuple(paths) == PLOT_NAMES
    for name, p in paths.items():
        assert p == tmp_path / "out" / f"{name}.png"
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size > 10_000
        img = imread(p)
        assert img.ndim == 3 and img.shape[2] in (3, 4)
        assert img.shape[0] > 300 and img.shape[1] > 600
        assert np.ptp(img[..., :3]) > 0.5  # not a blank image


def test_titles_and_no_pyplot_state():
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    figs = build_figures(square_log(), title="square.yaml, law exact")
    assert plt.get_fignums() == before
    for fig in figs.values():
        assert fig.get_suptitle().startswith("square.yaml, law exact: ")
    ax = figs["trajectories"].axes[0]
    assert ax.get_aspect() == 1.0
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()
    assert figs["setpoints"].axes[0].get_xlabel() == "time [s]"
    assert "[px]" in figs["pixel_error"].axes[0].get_ylabel()


def test_centroid_is_mean_of_live_uavs():
    log = square_log()
    fig = build_figures(log)["trajectories"]
    want = np.empty((log.ticks, 2))
    for k in range(log.ticks):
        live = [i for i in range(4) if log.alive[k, i]]
        want[k] = np.mean([log.positions[k, i, :2] for i in live], axis=0)
    c = line(fig, "centroid")
    np.testing.assert_allclose(c.get_xdata(), want[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.get_ydata(), want[:, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(formation_centre(log)[:, :2], want, rtol=0, atol=1e-12)
    tgt = line(fig, "target")
    np.testing.assert_array_equal(tgt.get_xdata(), log.target[:, 0])
    np.testing.assert_array_equal(tgt.get_ydata(), log.target[:, 1])
    # Start markers: target, centroid and the 4 UAVs; ends for 3 survivors + 2; one kill.
    assert len(line(fig, "start").get_xdata()) == 6
    assert len(line(fig, "end").get_xdata()) == 5
    kx, ky = line(fig, "killed").get_data()
    np.testing.assert_array_equal([kx[0], ky[0]], log.positions[KILL_TICK - 1, 2, :2])


def test_killed_uav_is_nan_after_kill():
    log = square_log()
    figs = build_figures(log)
    for name in ("trajectories", "pixel_error"):
        y = np.asarray(line(figs[name], "uav3").get_ydata(), dtype=float)
        assert np.isnan(y[KILL_TICK:]).all(), name
        assert np.isfinite(y[:KILL_TICK]).any(), name
    traj = line(figs["trajectories"], "uav3")
    np.testing.assert_array_equal(traj.get_xdata()[:KILL_TICK], log.positions[:KILL_TICK, 2, 0])
    # The survivors are drawn all along.
    for i in (1, 2, 4):
        assert np.isfinite(line(figs["trajectories"], f"uav{i}").get_ydata()).all()
    # The kill is marked on the time plots at the first non-live tick.
    k = line(figs["neighbour_distances"], "kill uav3")
    assert k.get_xdata()[0] == pytest.approx(log.t[KILL_TICK])


def test_neighbour_distances_hand_computed():
    log = square_log()
    fig = build_figures(log)["neighbour_distances"]

    def dist(k, i, j):
        return math.dist(log.positions[k, i], log.positions[k, j])

    # 0-based pairs: the full ring, then the ring of the survivors 1, 2, 4.
    before = [(0, 1), (1, 2), (2, 3), (3, 0)]
    after = [(0, 1), (1, 3), (3, 0)]
    want = {}
    for k in range(log.ticks):
        for p in before if k < KILL_TICK else after:
            want.setdefault(p, np.full(log.ticks, np.nan))[k] = dist(k, *p)
    got = neighbour_distances(log)
    assert list(got) == [(0, 1), (1, 2), (2, 3), (3, 0), (1, 3)]
    for (i, j), w in want.items():
        np.testing.assert_allclose(got[(i, j)], w, rtol=0, atol=1e-12)
        y = line(fig, f"uav{i + 1}-uav{j + 1}").get_ydata()
        np.testing.assert_allclose(y, w, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(line(fig, f"uav{i + 1}-uav{j + 1}").get_xdata(), log.t)
    np.testing.assert_array_equal(line(fig, "ideal").get_ydata(), [6.0, 6.0])
    assert "ideal a = 6 m" in fig.axes[0].get_legend_handles_labels()[1]


def test_two_uavs_make_one_pair():
    log = RunLog.empty(5, 2, side=4.0)
    log.positions[:] = [[0.0, 0.0, 7.0], [3.0, 4.0, 7.0]]
    fig = build_figures(log)["neighbour_distances"]
    pairs = [g for g in gids(fig) if g and g.startswith("uav")]
    assert pairs == ["uav1-uav2"]
    np.testing.assert_allclose(line(fig, "uav1-uav2").get_ydata(), 5.0, atol=1e-12)


def test_setpoints_and_pixel_error_data():
    log = square_log()
    figs = build_figures(log)
    sp = figs["setpoints"]
    np.testing.assert_array_equal(line(sp, "setpoint x").get_ydata(), log.setpoint[:, 0, 0])
    np.testing.assert_array_equal(line(sp, "setpoint y").get_ydata(), log.setpoint[:, 0, 1])
    assert np.isnan(line(sp, "setpoint x").get_ydata()[5:8]).all()

    pe = figs["pixel_error"]
    for i in range(4):
        want = np.where(log.detected[:, i] & log.alive[:, i],
                        np.hypot(log.pixel_error[:, i, 0], log.pixel_error[:, i, 1]), np.nan)
        np.testing.assert_allclose(line(pe, f"uav{i + 1}").get_ydata(), want,
                                   rtol=0, atol=1e-12)
    live = log.alive.sum(axis=1)
    frac = (log.detected & log.alive).sum(axis=1) / live
    np.testing.assert_allclose(line(pe, "fraction detecting", ax=1).get_ydata(), frac,
                               rtol=0, atol=1e-12)


@pytest.mark.filterwarnings("error")
def test_single_uav(tmp_path):
    log = RunLog.empty(20, 1, side=6.0)
    log.positions[:, 0] = np.stack([np.linspace(0, 5, 20), np.zeros(20), np.full(20, 7.0)], 1)
    log.target[:] = log.positions[:, 0] + [2.0, 0.0, -4.0]
    log.detected[:] = True
    log.pixel_error[:] = [10.0, -5.0]
    paths = write_plots(log, tmp_path, title="single")
    assert all(p.exists() for p in paths.values())
    figs = build_figures(log)
    nb = figs["neighbour_distances"]
    assert "single UAV: no neighbours" in texts(nb)
    assert gids(nb) == []  # no lines at all
    c = line(figs["trajectories"], "centroid")
    np.testing.assert_array_equal(c.get_xdata(), log.positions[:, 0, 0])
    assert neighbour_distances(log) == {}


@pytest.mark.filterwarnings("error")
def test_all_nan_log(tmp_path):
    """Nothing recorded (no positions, target, detections or setpoints): still 4 PNGs."""
    log = RunLog.empty(30, 3, side=6.0)
    paths = write_plots(log, tmp_path)
    for p in paths.values():
        assert imread(p).ndim == 3
    figs = build_figures(log)
    assert "no position data" in texts(figs["trajectories"])
    assert "no setpoints from uav1" in texts(figs["setpoints"])
    assert "no detections" in texts(figs["pixel_error"])
    assert np.isnan(line(figs["trajectories"], "centroid").get_ydata()).all()


@pytest.mark.filterwarnings("error")
def test_everyone_killed_and_all_nan_columns(tmp_path):
    log = square_log(kill=False)
    log.alive[40:, :] = False  # nobody live at the end
    log.alive[10:, 0] = False
    log.positions[:, 3] = np.nan  # uav4 never reported a position
    log.pixel_error[:, 1] = np.nan
    figs = build_figures(log)
    c = np.asarray(line(figs["trajectories"], "centroid").get_ydata(), dtype=float)
    assert np.isnan(c[40:]).all() and np.isfinite(c[:40]).all()
    # uav4 is left out of the centroid (no position), uav1 after tick 10 (not live).
    np.testing.assert_allclose(c[20], log.positions[20, 1:3, 1].mean(), atol=1e-12)
    frac = line(figs["pixel_error"], "fraction detecting", ax=1).get_ydata()
    assert np.isnan(frac[40:]).all()
    assert np.isnan(line(figs["pixel_error"], "uav2").get_ydata()).all()
    assert all(p.exists() for p in write_plots(log, tmp_path).values())


def test_plot_comparison(tmp_path):
    rows = [
        {"law": "mixing", "N": 6, "formation_error_rms": 0.8, "pixel_error_rms": 120.0},
        {"law": "mixing", "N": 3, "formation_error_rms": 0.5, "pixel_error_rms": 100.0},
        {"law": "original", "N": 3, "formation_error_rms": 1.1, "pixel_error_rms": None},
        {"law": "original", "N": 6, "formation_error_rms": 1.9, "pixel_error_rms": 150.0},
        {"law": "exact", "N": 4, "formation_error_rms": 0.7},
    ]
    series = comparison_series(rows, "N", "pixel_error_rms")
    assert list(series) == ["mixing", "original", "exact"]
    np.testing.assert_array_equal(series["mixing"][0], [3.0, 6.0])
    np.testing.assert_array_equal(series["mixing"][1], [100.0, 120.0])
    np.testing.assert_array_equal(series["original"][1], [np.nan, 150.0])
    np.testing.assert_array_equal(series["exact"][1], [np.nan])

    out = plot_comparison(rows, tmp_path / "cmp" / "vs_n.png", "N",
                          ["formation_error_rms", "pixel_error_rms"], "metrics against N")
    assert out == tmp_path / "cmp" / "vs_n.png"
    img = imread(out)
    assert img.ndim == 3 and img.shape[2] in (3, 4) and out.stat().st_size > 10_000
    single = plot_comparison(rows, tmp_path / "one.png", "N", "formation_error_rms", "one")
    assert single.exists()
    with pytest.raises(ValueError, match="y_keys"):
        plot_comparison(rows, tmp_path / "none.png", "N", [], "none")


def test_bearings_plot_lines_and_avoided_marks():
    """issue 16: one bearing line per UAV (degrees from the target), avoided ticks marked."""
    log = square_log()
    log.avoided[3:6, 0] = True
    ax = build_figures(log)["bearings"].axes[0]
    lines = {ln.get_gid(): ln for ln in ax.get_lines()}
    from formation_follower.sim.analysis.bearings import bearings

    want = bearings(log.positions, log.target)
    for i in range(log.size):
        y = np.asarray(lines[f"uav{i + 1}"].get_ydata(), dtype=float)
        ok = np.isfinite(y)
        assert np.allclose(y[ok], want[ok, i])
    assert len(lines["avoided uav1"].get_xdata()) == 3
    assert "avoided uav2" not in lines
