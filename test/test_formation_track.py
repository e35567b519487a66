"""formation-track: GPX to the track CSV, against ENU distances computed by hand, and its
one-line errors."""

import math

import pytest

from formation_follower.sim.world.track_file import read_track
from formation_follower.tools.formation_track import GpxError, main, read_gpx, to_csv

A, E2 = 6378137.0, 6.69437999014e-3  # WGS 84
LAT, LON = 50.1, 14.4

GPX = """<?xml version="1.0" encoding="UTF-8"?>
<gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1">
 <trk><name>ride</name><trkseg>
  <trkpt lat="50.1" lon="14.4"><ele>200.0</ele><time>2024-05-01T10:00:00Z</time></trkpt>
  <trkpt lat="50.1003" lon="14.4"><ele>201.5</ele><time>2024-05-01T10:00:10Z</time></trkpt>
 </trkseg><trkseg>
  <trkpt lat="50.1003" lon="14.4004"><ele>201.0</ele><time>2024-05-01T10:00:20.5Z</time></trkpt>
 </trkseg></trk>
</gpx>
"""


def hand_enu(dlat: float, dlon: float) -> tuple[float, float]:
    """East, north (m) of a small step: the radii of curvature at LAT times the angles."""
    s2 = math.sin(math.radians(LAT)) ** 2
    meridian = A * (1 - E2) / (1 - E2 * s2) ** 1.5  # M
    normal = A / math.sqrt(1 - E2 * s2)  # N
    return (normal * math.cos(math.radians(LAT)) * math.radians(dlon),
            meridian * math.radians(dlat))


def test_gpx_to_csv_by_hand(tmp_path, capsys):
    gpx = tmp_path / "ride.gpx"
    gpx.write_text(GPX, encoding="utf-8")
    assert main([str(gpx), "--elevation"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "t,x,y,z"
    rows = [[float(v) for v in line.split(",")] for line in out[1:]]
    assert rows[0] == [0.0, 0.0, 0.0, 0.0]
    north = hand_enu(0.0003, 0.0)[1]  # about 33.4 m
    east = hand_enu(0.0, 0.0004)[0]  # about 28.5 m
    assert rows[1][:3] == pytest.approx([10.0, 0.0, north], abs=2e-3)
    assert rows[2][:3] == pytest.approx([20.5, east, north], abs=2e-3)
    # up: the climb less the drop of the tangent plane, d^2 / 2R (about 0.1 mm here)
    assert rows[1][3] == pytest.approx(1.5, abs=2e-3)
    assert rows[2][3] == pytest.approx(1.0, abs=2e-3)
    # the CSV is a track file
    csv = tmp_path / "ride.csv"
    csv.write_text("\n".join(out) + "\n", encoding="utf-8")
    track = read_track(csv)
    assert list(track.t) == [0.0, 10.0, 20.5] and track.z is not None


def test_without_elevation(tmp_path):
    gpx = tmp_path / "ride.gpx"
    gpx.write_text(GPX.replace("<ele>201.5</ele>", ""), encoding="utf-8")
    text = to_csv(read_gpx(str(gpx)), elevation=False)
    assert text.splitlines()[0] == "t,x,y" and len(text.splitlines()) == 4
    with pytest.raises(GpxError) as err:
        to_csv(read_gpx(str(gpx)), elevation=True, name=str(gpx))
    assert str(err.value) == f"{gpx} line 5: trkpt without an ele (needed by --elevation)"


@pytest.mark.parametrize("old, new, reason", [
    ('lat="50.1003" lon="14.4">', 'lat="north" lon="14.4">',
     "line 5: trkpt lat 'north' is not a number"),
    ('lat="50.1003" lon="14.4">', 'lat="50.1003" lon="194.4">',
     "line 5: trkpt lon 194.4 is outside [-180, 180]"),
    ("<time>2024-05-01T10:00:10Z</time>", "", "line 5: trkpt without a time"),
    ("<time>2024-05-01T10:00:10Z</time>", "<time>yesterday</time>",
     "line 5: time 'yesterday' is not a time"),
    ("2024-05-01T10:00:20.5Z", "2024-05-01T09:00:00Z", "line 7: time goes backwards"),
    ("</trkseg></trk>", "</trkseg>", "line 9: not well-formed XML (mismatched tag)"),
])
def test_bad_gpx(tmp_path, capsys, old, new, reason):
    gpx = tmp_path / "bad.gpx"
    assert old in GPX
    gpx.write_text(GPX.replace(old, new, 1), encoding="utf-8")
    assert main([str(gpx)]) == 2
    err = capsys.readouterr().err
    assert err == f"formation-track: {gpx} {reason}\n"


def test_no_points_and_missing_file(tmp_path, capsys):
    gpx = tmp_path / "empty.gpx"
    gpx.write_text('<gpx version="1.1"><trk/></gpx>', encoding="utf-8")
    assert main([str(gpx)]) == 2
    assert capsys.readouterr().err == f"formation-track: {gpx}: no track points (trkpt)\n"
    assert main([str(tmp_path / "none.gpx")]) == 2
    assert capsys.readouterr().err == f"formation-track: {tmp_path / 'none.gpx'}: file not found\n"
