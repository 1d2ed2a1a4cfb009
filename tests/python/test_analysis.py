"""Fitting, extraction, validation and simulation through the bindings, each
against the CLI on the same input."""
import os
import signal
import threading
import time

import numpy as np
import pytest

import gearshift
from conftest import cli_error, cli_json, run_cli


@pytest.fixture(scope="module")
def first_gear(tmp_path_factory, data_dir):
    """The first engagements of c635-static (first gear's three repetitions), as
    a file both the CLI and the bindings read."""
    rec = gearshift.read_recording(data_dir / "recordings" / "c635-static.csv")
    keep = rec.time_s < 4.0
    part = gearshift.Recording(*(c[keep] for c in rec.columns().values()),
                               metadata=rec.metadata)
    path = tmp_path_factory.mktemp("first-gear") / "c635-first-gear.csv"
    part.save(path)
    return path


@pytest.mark.parametrize("shape", ["linear", "cubic"])
def test_the_fit_gives_the_cli_s_sse_and_knots_on_the_same_file(first_gear, shape):
    columns = gearshift.read_csv(first_gear)
    ours = gearshift.fit(columns["engagement_m"], columns["force_engagement_n"],
                         segments=(1, 6), shape=shape)
    cli = cli_json("fit", first_gear, "--x", "engagement_m", "--y", "force_engagement_n",
                   "--segments", "1..6", "--shape", shape)
    assert ours["chosen_segments"] == cli["chosen_segments"]
    assert ours["noise_sigma"] == cli["noise_sigma"]
    assert ours["points"] == cli["points"]
    assert [f["segments"] for f in ours["fits"]] == [f["segments"] for f in cli["fits"]]
    for mine, theirs in zip(ours["fits"], cli["fits"]):
        assert mine["sse"] == theirs["sse"]  # the same computation: bit for bit
        assert mine["criterion"] == theirs["criterion"]
        assert mine["knots_x"].tolist() == theirs["knots_x"]
        assert mine["knots_y"].tolist() == theirs["knots_y"]


def test_a_fit_of_bad_values_raises_the_one_line_message():
    with pytest.raises(gearshift.InputError, match="segments") as error:
        gearshift.fit([0, 1, 2], [0, 1, 2], segments=(3, 1))
    assert error.value.where == "segments"
    with pytest.raises(gearshift.InputError, match="shape"):
        gearshift.fit([0, 1, 2], [0, 1, 2], shape="quadratic")
    with pytest.raises(gearshift.InputError, match="min_length"):
        gearshift.fit([0, 1, 2], [0, 1, 2], min_length=-1.0)
    with pytest.raises(gearshift.InputError, match="finite"):
        gearshift.fit([0, 1, 2], [0, float("nan"), 2])
    with pytest.raises(gearshift.InputError, match="at least 2"):
        gearshift.fit([0.0], [1.0])


def test_extraction_gives_the_cli_s_profile_and_summary(tmp_path, data_dir):
    recordings = [data_dir / "recordings" / "c635-static.csv",
                  data_dir / "recordings" / "c635-crossgate.csv"]
    profile, summary = gearshift.extract(recordings, pattern="c635")
    out = tmp_path / "cli.toml"
    cli = cli_json("extract", *recordings, "--pattern", "c635", "-o", out)
    assert profile.fingerprint == gearshift.load_gearbox(out).fingerprint
    for key in ("gears", "planes", "crossgate", "samples", "warnings", "profile"):
        assert summary[key] == cli[key], key
    assert summary["recordings"] == [str(r) for r in recordings]
    # Recordings in memory extract alike.
    in_memory = [gearshift.read_recording(r) for r in recordings]
    assert gearshift.extract(in_memory, pattern="c635")[0].fingerprint == profile.fingerprint


def test_extraction_without_a_gear_s_data_raises_naming_the_gear(first_gear):
    with pytest.raises(gearshift.InputError) as error:
        gearshift.extract([first_gear], pattern="c635")
    assert str(error.value) == cli_error("extract", first_gear, "--pattern", "c635", "-o",
                                         str(first_gear) + ".toml")
    profile, summary = gearshift.extract([first_gear], pattern="c635", allow_missing_gears=True)
    assert [g["name"] for g in summary["gears"] if not g["from_pattern"]] == ["1"]
    assert summary["warnings"]


def test_validation_gives_the_cli_s_report_and_the_rendered_recording(first_gear, tmp_path):
    report, rendered = gearshift.validate("c635", first_gear)
    rendered_path = tmp_path / "rendered.csv"
    cli = cli_json("validate", "--profile", "c635", "--recording", first_gear,
                   "--rendered", rendered_path)
    for key in ("gears", "crossgate", "worst_rms_percent", "worst_branch", "samples",
                "worst_branch_travel_percent", "replay"):
        assert report[key] == cli[key], key
    assert [g["gear"] for g in report["gears"]] == ["1"]
    np.testing.assert_array_equal(rendered.force_engagement_n,
                                  gearshift.read_recording(rendered_path).force_engagement_n)
    np.testing.assert_array_equal(rendered.time_s, gearshift.read_recording(first_gear).time_s)


def test_validation_of_bad_options_raises_the_cli_s_message(first_gear):
    with pytest.raises(gearshift.InputError) as error:
        gearshift.validate("c635", first_gear, method="no-such-method")
    assert str(error.value) == cli_error("validate", "--profile", "c635", "--recording",
                                         first_gear, "--method", "no-such-method")
    with pytest.raises(gearshift.InputError, match="profile"):
        gearshift.validate(42, first_gear)


SHORT = ["sequence:N,1,N"]


def test_a_simulation_returns_its_summary_and_every_cycle():
    summary, telemetry = gearshift.simulate("c635", grip="firm", maneuver=SHORT)
    assert summary["gears_reached"] == ["1"]
    assert summary["fault"] == "none" and summary["checks"]["passed"]
    # Every cycle, then the row of how the run ended: the zero torque written
    # when the loop stopped (docs/telemetry.md).
    assert len(telemetry) == summary["ticks"] + 1 == summary["samples_logged"]
    assert summary["telemetry_dropped"] == 0
    assert telemetry.commanded_force_engagement_n[-1] == 0.0 and telemetry.ramp_scale[-1] == 0.0
    period = 1.0 / summary["control_rate_hz"]
    np.testing.assert_allclose(np.diff(telemetry.time_s), period, rtol=1e-6)
    assert telemetry.meta("gearbox") == "c635"
    assert telemetry.meta("command").startswith("python: gearshift.simulate(gearbox='c635'")
    commanded = np.hypot(telemetry.commanded_force_selection_n,
                         telemetry.commanded_force_engagement_n)
    assert np.max(commanded) == pytest.approx(summary["max_knob_force_n"], rel=1e-4)


def test_a_telemetry_log_as_a_recording_is_the_knob_and_the_load_cell():
    _, telemetry = gearshift.simulate("c635", grip="firm", maneuver=SHORT)
    rec = telemetry.to_recording()
    assert len(rec) == len(telemetry)
    np.testing.assert_array_equal(rec.time_s, telemetry.time_s)
    np.testing.assert_array_equal(rec.engagement_m, telemetry.engagement_m)
    np.testing.assert_array_equal(rec.force_engagement_n, telemetry.sensor_force_engagement_n)
    assert rec.meta("gearbox") == "c635"  # the provenance comes along


def test_a_simulation_is_the_cli_s_for_the_same_options(tmp_path):
    log = tmp_path / "py.csv"
    summary, telemetry = gearshift.simulate("c510", grip="firm", maneuver=SHORT, seed=3, log=log)
    cli = cli_json("simulate", "--gearbox", "c510", "--grip", "firm", "--maneuver", SHORT[0],
                   "--seed", "3", "--log", tmp_path / "cli.csv")
    for key in ("ticks", "gears_reached", "max_knob_force_n", "final_knob_position_m",
                "peak_engagement_force_n", "violation_counts"):
        assert summary[key] == cli[key], key
    cli_log = gearshift.read_telemetry(tmp_path / "cli.csv")
    np.testing.assert_array_equal(telemetry.commanded_force_engagement_n,
                                  cli_log.commanded_force_engagement_n)
    assert summary["log"] == str(log) and len(gearshift.read_telemetry(log)) == len(telemetry)


def test_a_simulation_with_a_gearbox_in_memory_logs_its_name_and_fingerprint():
    box = gearshift.load_gearbox("c514")
    _, telemetry = gearshift.simulate(box, maneuver=SHORT, grip="firm")
    assert telemetry.meta("gearbox_name") == box.name
    assert telemetry.meta("gearbox_fingerprint") == box.fingerprint


def test_a_simulation_without_telemetry_returns_the_summary_alone(tmp_path):
    summary, telemetry = gearshift.simulate("c635", grip="firm", maneuver=SHORT, telemetry=False)
    assert telemetry is None
    assert summary["gears_reached"] == ["1"] and summary["samples_logged"] == 0
    log = tmp_path / "kept.csv"  # a log to keep is still written
    summary, telemetry = gearshift.simulate("c635", grip="firm", maneuver=SHORT, telemetry=False,
                                            log=log)
    assert telemetry is None
    assert len(gearshift.read_telemetry(log)) == summary["samples_logged"] == summary["ticks"] + 1


def test_a_simulation_never_replaces_a_file_unless_forced(tmp_path):
    log = tmp_path / "kept.csv"
    log.write_text("mine\n")
    with pytest.raises(gearshift.InputError, match="force=True") as error:
        gearshift.simulate("c635", maneuver=SHORT, log=log)
    assert error.value.where == "log"
    assert log.read_text() == "mine\n"


def test_a_simulation_of_bad_options_raises_the_cli_s_message():
    with pytest.raises(gearshift.InputError) as error:
        gearshift.simulate("c635", grip="iron")
    assert str(error.value) == cli_error("simulate", "--gearbox", "c635", "--grip", "iron")
    with pytest.raises(gearshift.InputError) as error:
        gearshift.simulate("c635", maneuver=["sequence:1,9"])
    assert str(error.value) == cli_error("simulate", "--gearbox", "c635", "--maneuver",
                                         "sequence:1,9")
    with pytest.raises(gearshift.InputError, match="rate"):
        gearshift.simulate(rate_hz=123.0)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(),
                    reason="signals reach the main thread only")
def test_ctrl_c_stops_a_simulation_with_its_log_complete_so_far(tmp_path):
    log = tmp_path / "stopped.csv"
    signalled = []

    def interrupt():
        signalled.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.2, interrupt)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        gearshift.simulate("c635", duration_s=600.0, log=log)
    stopped_after_s = time.monotonic() - signalled[0]
    timer.join()
    telemetry = gearshift.read_telemetry(log)
    # Stopped at once, not at the end of the 600 s (Python's own handler would
    # raise only when the call returned).
    assert stopped_after_s < 0.5
    assert 0 < len(telemetry) and telemetry.time_s[-1] < 599.0
    assert telemetry.commanded_force_engagement_n[-1] == 0.0
    np.testing.assert_allclose(np.diff(telemetry.time_s), telemetry.time_s[1] - telemetry.time_s[0],
                               rtol=1e-6)
