"""Parameter loading and validation (core/params/), the ``formation-params`` CLI.

Expected values are the printed ones of the config files and of the thesis's figures
33-35 and Table 4, not values read back from the code under test.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle
import typing
from pathlib import Path

import pytest

from formation_follower.core.params import specs
from formation_follower.core.params.files import load_params_file
from formation_follower.core.params.follower_params import (
    PARAM_SPECS,
    SPEC_BY_NAME,
    FollowerParams,
    make_params,
)
from formation_follower.core.params.specs import ParameterError
from formation_follower.tools.params_cli import main as params_cli

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
DATA = Path(__file__).resolve().parent / "data"


def _one_line(msg: str) -> str:
    assert "\n" not in msg.strip(), msg
    return msg


def _write(tmp_path: Path, text: str, name: str = "p.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# --------------------------------------------------------------------------- config files
@pytest.mark.parametrize("name, law, cin, cout", [
    ("original.yaml", "original", "cameraCoords", "velocity"),
    ("exact.yaml", "exact", "relativeDifference", "velocity"),
    ("mixing.yaml", "mixing", "relativeDifference", "relativeMove"),
])
def test_config_files_load_with_their_law(name, law, cin, cout):
    warnings: list[str] = []
    p = load_params_file(CONFIG / name, warnings=warnings)
    assert p.law == law
    assert (p.controlInput, p.controlOutput) == (cin, cout)
    assert warnings == []  # every key of the project's own files is known and used
    assert p.tau_a == 5 and p.rate == 25.0
    assert math.isclose(p.dt, 0.04)
    assert (p.c11, p.c12, p.c21, p.c22) == (80000.0, 0.0, 0.0, 24000.0)


def test_fig34_as_printed():
    warnings: list[str] = []
    p = load_params_file(CONFIG / "thesis_fig34.yaml", warnings=warnings)
    # figure 34 prints no 'algorithm': the law comes from controlInput + controlOutput
    assert p.law == "original"
    assert (p.controlInput, p.controlOutput) == ("cameraCoords", "velocity")
    assert p.defaultDistance == 10.0 and p.d_left == 10.0 and p.d_right == 10.0
    assert p.cx == 0.22 and p.cz == -0.07 and p.cy == 0.0 and p.cpitch == 0.7
    assert p.intersectionRule == "naive"
    assert p.alpha == 1.5 and p.expFiltConst == 0.2 and p.distanceTimeout == 0.3
    assert p.yawDifferenceConstant == 0.13 and p.delayThreshold == 0.8
    assert p.useTargetKalman is False and p.undistortTarget is False  # YAML 1.1 'no'
    assert p.targetName == "uav5"
    assert math.isclose(p.target_depth, 4.0)
    # printed keys without a meaning warn, and say so
    joined = "\n".join(warnings)
    for key in ("partialMoveRatio", "addNoise", "odometryDelay"):
        assert key in joined
    assert all("no effect" in w for w in warnings)


@pytest.mark.parametrize("name, key, raw", [
    ("thesis_fig33_as_printed.yaml", "NNpxRadius", "}8"),
    ("thesis_fig35_as_printed.yaml", "c11", "}8000"),
])
def test_printed_figure_files_are_refused_with_one_line(name, key, raw):
    path = DATA / name
    with pytest.raises(ParameterError) as ei:
        load_params_file(path)
    msg = _one_line(str(ei.value))
    assert name in msg
    assert key in msg
    assert repr(raw) in msg or raw in msg
    # a reason after the value
    tail = msg.split(raw, 1)[1]
    assert len(tail.strip(" ':()")) > 5, msg


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ParameterError) as ei:
        load_params_file(path)
    msg = _one_line(str(ei.value))
    assert "nope.yaml" in msg and "no such" in msg


# --------------------------------------------------------------------------- bad values
@pytest.mark.parametrize("values, key", [
    ({"algorithm": "pid"}, "algorithm"),
    ({"rate": -5.0}, "rate"),
    ({"rate": 0.0}, "rate"),
    ({"expFiltConst": 0.0}, "expFiltConst"),
    ({"expFiltConst": 1.5}, "expFiltConst"),
    ({"formationShapeWeight": 1.5}, "formationShapeWeight"),
    ({"formationShapeWeight": -1.01}, "formationShapeWeight"),
    ({"tau_a": 0}, "tau_a"),
    ({"tau_a": 2.5}, "tau_a"),
    ({"alpha": float("nan")}, "alpha"),
    ({"maxVelocity": float("inf")}, "maxVelocity"),
    ({"defaultDistance": 0.0}, "defaultDistance"),
    ({"intersectionRule": "strict"}, "intersectionRule"),
    ({"useLASER": "maybe"}, "useLASER"),
    ({"c11": "lots"}, "c11"),
    ({"formationSize": True}, "formationSize"),
])
def test_bad_values_are_refused(values, key):
    with pytest.raises(ParameterError) as ei:
        make_params(values, where="test.yaml")
    msg = _one_line(str(ei.value))
    assert msg.startswith("test.yaml: ")
    assert key in msg
    assert str(next(iter(values.values()))) in msg or repr(next(iter(values.values()))) in msg


def test_negative_rate_in_a_file(tmp_path):
    path = _write(tmp_path, "/**:\n  ros__parameters:\n    rate: -25.0\n")
    with pytest.raises(ParameterError) as ei:
        load_params_file(path)
    msg = _one_line(str(ei.value))
    assert str(path) in msg and "rate" in msg and "-25" in msg and "must be" in msg


@pytest.mark.parametrize("values", [
    {"algorithm": "original", "controlInput": "relativeDifference"},
    {"algorithm": "exact", "controlOutput": "relativeMove"},
    {"algorithm": "mixing", "controlInput": "cameraCoords", "controlOutput": "relativeMove"},
])
def test_algorithm_contradicting_control_keys(values):
    with pytest.raises(ParameterError) as ei:
        make_params(values)
    msg = _one_line(str(ei.value))
    assert "contradicts" in msg and values["algorithm"] in msg


def test_camera_coords_with_relative_move_is_not_a_law():
    with pytest.raises(ParameterError) as ei:
        make_params({"controlInput": "cameraCoords", "controlOutput": "relativeMove"})
    msg = _one_line(str(ei.value))
    assert "cameraCoords" in msg and "relativeMove" in msg and "not one of" in msg


@pytest.mark.parametrize("cin, cout, law", [
    ("cameraCoords", "velocity", "original"),
    ("relativeDifference", "velocity", "exact"),
    ("relativeDifference", "relativeMove", "mixing"),
])
def test_law_from_control_keys(cin, cout, law):
    p = make_params({"controlInput": cin, "controlOutput": cout})
    assert p.law == law


@pytest.mark.parametrize("c", [
    (1.0, 0.0, 0.0, -1.0),          # indefinite
    (-80000.0, 0.0, 0.0, -24000.0),  # negative definite (det > 0, c11 < 0)
    (80000.0, 50000.0, 50000.0, 24000.0),  # det = 1.92e9 - 2.5e9 < 0
    (0.0, 0.0, 0.0, 24000.0),        # singular
])
def test_sigma_not_positive_definite(c):
    keys = ("c11", "c12", "c21", "c22")
    with pytest.raises(ParameterError) as ei:
        make_params(dict(zip(keys, c, strict=True)))
    assert "positive definite" in _one_line(str(ei.value))


def test_sigma_not_symmetric():
    with pytest.raises(ParameterError) as ei:
        make_params({"c12": 10.0, "c21": 0.0})
    assert "symmetric" in _one_line(str(ei.value))


def test_sigma_inverse_by_hand():
    # [[4, 1], [1, 2]]^-1 = 1/7 [[2, -1], [-1, 4]]
    p = make_params({"c11": 4, "c12": 1, "c21": 1, "c22": 2})
    i11, i12, i21, i22 = p.sigma_inv
    assert math.isclose(i11, 2 / 7) and math.isclose(i22, 4 / 7)
    assert math.isclose(i12, -1 / 7) and math.isclose(i21, -1 / 7)


def test_formation_below_target_is_refused():
    with pytest.raises(ParameterError) as ei:
        make_params({"formationAltitude": 3.0, "supposedInitialHeight": 3.0})
    assert "formationAltitude" in _one_line(str(ei.value))


# --------------------------------------------------------------------------- warnings
def test_unknown_keys_warn_and_are_not_used(tmp_path):
    path = _write(tmp_path, "/**:\n  ros__parameters:\n    alfa: 3.0\n    alpha: 2.0\n")
    warnings: list[str] = []
    p = load_params_file(path, warnings=warnings)
    assert any("alfa" in w and "unknown" in w for w in warnings), warnings
    assert p.alpha == 2.0
    assert "alfa" not in p.as_dict()
    with pytest.raises(AttributeError):
        _ = p.alfa


def test_keys_without_effect_warn():
    no_effect = [s.name for s in PARAM_SPECS if not s.effect]
    assert {"samplingTime", "partialMoveRatio", "odometryDelay"} <= set(no_effect)
    warnings: list[str] = []
    make_params({"samplingTime": 333.33, "alpha": 1.0}, warnings=warnings)
    assert len(warnings) == 1 and "samplingTime" in warnings[0] and "no effect" in warnings[0]


def test_no_warnings_list_is_fine(capsys, caplog):
    """Without a warnings list an unknown key and a key without effect pass silently:
    the same parameters as with a list (which gets both lines), nothing printed or
    logged, no Python warning."""
    import warnings as python_warnings

    values = {"bogus": 1, "samplingTime": 1.0, "alpha": 2.0}
    found: list[str] = []
    listed = make_params(values, warnings=found)
    assert len(found) == 2 and "bogus" in found[0] and "samplingTime" in found[1], found
    with python_warnings.catch_warnings():
        python_warnings.simplefilter("error")
        silent = make_params(values)
    assert silent == listed and (silent.alpha, silent.samplingTime) == (2.0, 1.0)
    assert capsys.readouterr() == ("", "") and not caplog.records


def test_yaml_11_no_is_false(tmp_path):
    path = _write(tmp_path, "useLASER: no\nuseTargetKalman: yes\nundistortTarget: off\n")
    p = load_params_file(path)
    assert p.useLASER is False and p.useTargetKalman is True and p.undistortTarget is False
    # and the same words given as strings (a --set override, a quoted YAML value)
    p = make_params({"useLASER": "no", "useCorrectedTarget": "Yes"})
    assert p.useLASER is False and p.useCorrectedTarget is True


def test_int_accepted_for_a_double(tmp_path):
    path = _write(tmp_path, "c11: 80000\nrate: 25\nalpha: 1\n")
    p = load_params_file(path)
    assert p.c11 == 80000.0 and type(p.c11) is float
    assert type(p.rate) is float and type(p.alpha) is float
    # a whole float for an int is accepted too, a fractional one not (above)
    assert make_params({"tau_a": 5.0}).tau_a == 5 and type(make_params({"tau_a": 5.0}).tau_a) is int


def test_yaml_11_exponent_without_dot_is_read_as_a_double(tmp_path):
    # PyYAML (YAML 1.1) reads 8e4 as the string '8e4'
    path = _write(tmp_path, "c11: 8e4\n")
    assert load_params_file(path).c11 == 80000.0


def test_flat_and_ros_forms_and_node_sections(tmp_path):
    text = ("/**:\n  ros__parameters:\n    alpha: 1.0\n"
            "/uav1/follower:\n  ros__parameters:\n    alpha: 2.0\n"
            "other:\n  ros__parameters:\n    alpha: 3.0\n")
    path = _write(tmp_path, text)
    assert load_params_file(path).alpha == 2.0  # /** then the follower section
    assert load_params_file(path, node_name="other").alpha == 3.0


def test_overrides_apply_over_the_file():
    p = load_params_file(CONFIG / "mixing.yaml", overrides={"beta": 2.0, "alpha": 1})
    assert p.beta == 2.0 and p.alpha == 1.0 and p.law == "mixing"
    with pytest.raises(ParameterError) as ei:
        load_params_file(CONFIG / "mixing.yaml", overrides={"beta": -1.0})
    msg = _one_line(str(ei.value))
    assert "overrides" in msg and "beta" in msg


def test_overrides_warn_only_about_themselves():
    warnings: list[str] = []
    load_params_file(CONFIG / "original.yaml", overrides={"alpha": 1.0}, warnings=warnings)
    assert warnings == []  # the file has no unknown or no-effect key, alpha has an effect
    warnings = []
    load_params_file(CONFIG / "original.yaml", overrides={"alfa": 1.0, "samplingTime": 40.0},
                     warnings=warnings)
    assert len(warnings) == 2, warnings
    assert "alfa" in warnings[0] and "samplingTime" in warnings[1]
    # the file's own no-effect keys are reported once, not again for the overrides
    warnings = []
    load_params_file(CONFIG / "thesis_fig34.yaml", overrides={"alpha": 1.0}, warnings=warnings)
    assert len(warnings) == 3, warnings


def test_override_of_control_input_changes_the_law():
    # figure 34 names the law by controlInput + controlOutput only: overriding one of
    # them picks another law (the resolved 'algorithm' must not pin the old one)
    p = load_params_file(CONFIG / "thesis_fig34.yaml",
                         overrides={"controlInput": "relativeDifference"})
    assert p.law == "exact"
    p = load_params_file(CONFIG / "thesis_fig34.yaml", overrides={"algorithm": "original"})
    assert p.law == "original"
    # a file that states 'algorithm' keeps it: a contradicting override is refused
    with pytest.raises(ParameterError):
        load_params_file(CONFIG / "original.yaml", overrides={"controlInput": "relativeDifference"})


def test_replace_validates():
    p = make_params({"algorithm": "exact"})
    assert p.replace(alpha=0.5).alpha == 0.5
    with pytest.raises(ParameterError):
        p.replace(expFiltConst=0.0)


def test_params_survive_pickle_and_deepcopy():
    # the multiprocess launcher and the scenario code copy parameter objects
    p = load_params_file(CONFIG / "exact.yaml")
    for q in (pickle.loads(pickle.dumps(p)), copy.deepcopy(p), copy.copy(p)):
        assert isinstance(q, FollowerParams)
        assert q.law == "exact" and q.as_dict() == p.as_dict()


def test_left_right_distances():
    p = make_params({"defaultDistance": 6.0, "leftDistance": 5.0})
    assert p.d_left == 5.0 and p.d_right == 6.0


# --------------------------------------------------------------------------- spec table
def test_every_spec_is_documented_and_its_default_passes_its_check():
    names = [s.name for s in PARAM_SPECS]
    assert len(names) == len(set(names))
    for s in PARAM_SPECS:
        assert isinstance(s.description, str) and s.description.strip(), s.name
        assert isinstance(s.unit, str), s.name
        assert s.check(s.default) == s.default, s.name
        assert isinstance(s.check(s.default), s.type), s.name
    # the defaults together make a valid parameter set
    make_params({})


def _leaf_fields(cls, prefix=""):
    """(dotted name, field, annotation) of every key: a block's fields as block.key."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if specs.BLOCK_KEY in f.metadata:
            yield from _leaf_fields(f.metadata[specs.BLOCK_KEY], f"{prefix}{f.name}.")
        else:
            yield prefix + f.name, f, hints[f.name]


def test_the_fields_are_the_spec_table():
    # one row per field (a block's as block.key), in declaration order, typed as annotated,
    # defaults of that type
    leaves = list(_leaf_fields(FollowerParams))
    assert [name for name, _, _ in leaves] == [s.name for s in PARAM_SPECS]
    for (_, f, hint), s in zip(leaves, PARAM_SPECS, strict=True):
        assert hint is s.type and type(s.default) is s.type, s.name
        assert f.default == s.default, s.name
    assert FollowerParams.__slots__ and not hasattr(make_params({}), "__dict__")
    with pytest.raises(dataclasses.FrozenInstanceError):
        make_params({}).rate = 1.0  # type: ignore[misc]


def test_a_block_reads_nested_and_dotted_keys():
    nested = make_params({"feed_forward": {"enabled": True, "lead_time": 0.5}})
    dotted = make_params({"feed_forward.enabled": True, "feed_forward.lead_time": 0.5})
    assert nested == dotted and nested.feed_forward.lead_time == 0.5
    assert nested.values["feed_forward.enabled"] is True
    assert nested.replace(**{"feed_forward.lead_time": 2.0}).feed_forward.enabled is True
    with pytest.raises(ParameterError, match=r"feed_forward.lead_time = -1.0: must be >= 0"):
        make_params({"feed_forward": {"lead_time": -1.0}})


def test_a_field_must_be_declared_with_param():
    @dataclasses.dataclass(frozen=True)
    class Declared:
        length: float = specs.param(1.0, "m", "a length", min=0.0)
        plain: float = 2.0
        pair: tuple = specs.param((1.0, 2.0), "m", "two lengths")  # type: ignore[type-var]

    length, plain, pair = dataclasses.fields(Declared)
    got = specs.spec_of("length", float, length.metadata)
    assert (got.name, got.type, got.default, got.unit, got.min) == ("length", float, 1.0, "m",
                                                                     0.0)
    with pytest.raises(TypeError, match="plain: declare it with param"):
        specs.spec_of("plain", float, plain.metadata)
    with pytest.raises(TypeError, match="pair: type .* is not bool, int, float or str"):
        specs.spec_of("pair", tuple, pair.metadata)


def test_table4_keys_are_all_known():
    table4 = ("formationSize formationAltitude cx cy cz croll cpitch cyaw whyconSet "
              "controlInput controlOutput intersectionRule useTargetKalman "
              "useNeighboursKalman useCorrectedTarget undistortTarget rate tau_a c11 c12 c21 "
              "c22 defaultDistance distanceThreshold alpha noDoZone formationShapeWeight "
              "yawDifferenceConstant distanceTimeout maxVelocity beta expFiltConst "
              "targetPositionType neighbourPositionType neighboursPxOffset delayThreshold")
    for key in table4.split():
        assert key in SPEC_BY_NAME, key


# --------------------------------------------------------------------------- CLI
@pytest.mark.parametrize("name, law", [("original.yaml", "original"),
                                       ("exact.yaml", "exact"),
                                       ("mixing.yaml", "mixing"),
                                       ("thesis_fig34.yaml", "original")])
def test_cli_good_file(capsys, name, law):
    rc = params_cli([str(CONFIG / name)])
    out, err = capsys.readouterr()
    assert rc == 0
    assert f"{law} law" in out.splitlines()[0]
    assert "alpha" in out and "expFiltConst" in out


def test_cli_override(capsys):
    rc = params_cli([str(CONFIG / "original.yaml"), "alpha=0.75"])
    out, _ = capsys.readouterr()
    assert rc == 0
    line = next(x for x in out.splitlines() if x.startswith("alpha "))
    assert "0.75" in line


@pytest.mark.parametrize("path, key", [
    (DATA / "thesis_fig33_as_printed.yaml", "NNpxRadius"),
    (DATA / "thesis_fig35_as_printed.yaml", "c11"),
    (CONFIG / "does_not_exist.yaml", "no such"),
])
def test_cli_bad_file(capsys, path, key):
    rc = params_cli([str(path)])
    out, err = capsys.readouterr()
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert path.name in lines[0] and key in lines[0]


def test_cli_bad_override(capsys):
    rc = params_cli([str(CONFIG / "original.yaml"), "rate=-1"])
    _, err = capsys.readouterr()
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "rate" in err
