"""Gearbox profiles through the bindings: load, inspect, write."""
import numpy as np
import pytest

import gearshift
from conftest import cli_error, run_cli


def test_every_built_in_gearbox_loads_with_its_gears_and_planes():
    names = gearshift.gearbox_names()
    assert {"c510", "c514", "c635", "rd6"} <= set(names)
    for name in names:
        box = gearshift.load_gearbox(name)
        assert box.name and box.origin
        assert [g.name for g in box.gears][-1] == "R" or "R" in [g.name for g in box.gears]
        selections = [p["selection_m"] for p in box.planes]
        assert selections == sorted(selections)
        for gear in box.gears:
            assert 0 <= gear.plane < len(box.planes)
            assert gear.direction in (-1, 1)
            assert len(gear.push) >= 2 and len(gear.pull) >= 2


def test_a_curve_evaluates_at_its_knots_and_between_them():
    push = gearshift.load_gearbox("c635").gear("1").push
    np.testing.assert_allclose(push(push.x_m), push.force_n, rtol=0, atol=1e-9)
    middle = 0.5 * (push.x_m[3] + push.x_m[4])
    assert push(middle) == pytest.approx(0.5 * (push.force_n[3] + push.force_n[4]))
    assert push.peak_abs_n == pytest.approx(np.max(np.abs(push.force_n)))
    assert push(push.x_m[-1] + 1.0) == pytest.approx(push.force_n[-1])  # held outside


def test_the_toml_text_reads_back_to_the_same_profile(tmp_path):
    box = gearshift.load_gearbox("c514")
    again = gearshift.Gearbox.from_toml(box.to_toml())
    assert again.fingerprint == box.fingerprint
    path = tmp_path / "c514-copy.toml"
    box.save(path)
    assert gearshift.load_gearbox(path).fingerprint == box.fingerprint
    with pytest.raises(gearshift.InputError, match="force=True"):
        box.save(path)


def test_the_fingerprint_is_the_one_a_telemetry_log_records(tmp_path):
    log = tmp_path / "run.csv"
    run_cli("simulate", "--gearbox", "c510", "--maneuver", "hold:0.1", "--log", log)
    recorded = gearshift.read_telemetry(log).meta("gearbox_fingerprint")
    assert recorded == gearshift.load_gearbox("c510").fingerprint


def test_a_bad_profile_raises_the_message_the_cli_prints(tmp_path):
    text = gearshift.load_gearbox("c635").to_toml().replace("engaged_m = ", "engaged_m = -", 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(gearshift.InputError) as error:
        gearshift.load_gearbox(bad)
    assert str(error.value) == cli_error("gearbox", "check", bad)
    assert str(bad) in str(error.value) and "engaged_m" in str(error.value)
    with pytest.raises(gearshift.InputError, match="<string>:"):
        gearshift.Gearbox.from_toml(text)


def test_an_unknown_name_or_gear_is_refused():
    with pytest.raises(gearshift.InputError, match="no-such-box"):
        gearshift.load_gearbox("no-such-box")
    with pytest.raises(gearshift.InputError, match="'9'"):
        gearshift.load_gearbox("c635").gear("9")


def test_force_shortfalls_name_the_parts_gearbox_check_names():
    parts = gearshift.load_gearbox("c635").force_shortfalls("thesis-dc")
    stdout, _ = run_cli("gearbox", "check", "c635", "--device", "thesis-dc", expect=1)
    assert parts, "c635 needs more force than thesis-dc gives"
    for part in parts:
        assert part["part"] in stdout and f"{part['peak_n']:.1f} N" in stdout
    assert gearshift.load_gearbox("c635").force_shortfalls("thesis-akd") == []
    with pytest.raises(gearshift.InputError, match="no-such-device"):
        gearshift.load_gearbox("c635").force_shortfalls("no-such-device")


def test_a_profile_s_selection_curves_and_peak_are_its_own():
    box = gearshift.load_gearbox("c635")
    assert box.description and isinstance(box.notes, list)
    assert box.format_version in (1, 2)
    assert len(box.crossgate) >= 2 and box.crossgate  # a curve is truthy when it has knots
    assert len(box.reverse) >= 2
    selections = [p["selection_m"] for p in box.planes]
    assert min(selections) <= box.reverse_boundary_m <= max(selections)
    curves = [box.crossgate, box.reverse] + [c for g in box.gears for c in (g.push, g.pull, g.across)]
    assert box.peak_force_n == pytest.approx(max(c.peak_abs_n for c in curves if c))
    assert box.gear("1").push.interpolation in (gearshift.Interpolation.LINEAR,
                                                gearshift.Interpolation.MONOTONE_CUBIC)


def test_the_module_names_the_cli_s_version_and_its_device_presets():
    stdout, _ = run_cli("--version")
    assert stdout.split() == ["gearshift", gearshift.__version__]
    assert {"thesis-akd", "thesis-dc"} <= set(gearshift.device_names())
    assert gearshift.DISCRIMINATION_THRESHOLD_PERCENT == 3.2


def test_every_gear_attribute_is_the_profile_file_s_value():
    """The Gear objects against the TOML gearshift writes, read by Python's own
    parser: every scalar of every gear of every shipped profile, and the knots."""
    import tomllib

    for name in gearshift.gearbox_names():
        box = gearshift.load_gearbox(name)
        document = tomllib.loads(box.to_toml())
        assert document["name"] == box.name
        for gear, written in zip(box.gears, document["gears"], strict=True):
            for key, value in written.items():
                if key == "plane":
                    assert box.planes[gear.plane]["name"] == value, (name, gear.name)
                elif key in ("push", "pull", "across"):
                    curve = getattr(gear, key)
                    assert curve.x_m.tolist() == value["x_m"], (name, gear.name, key)
                    assert curve.force_n.tolist() == value["force_n"], (name, gear.name, key)
                else:
                    assert getattr(gear, key) == value, (name, gear.name, key)
