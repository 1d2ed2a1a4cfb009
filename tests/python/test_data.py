"""Recordings, telemetry logs and CSV files through the bindings."""
import numpy as np
import pytest

import gearshift
from conftest import cli_error


def test_a_shipped_recording_reads_as_five_equal_numpy_columns(data_dir):
    rec = gearshift.read_recording(data_dir / "recordings" / "c635-static.csv")
    columns = rec.columns()
    assert list(columns) == ["time_s", "selection_m", "engagement_m", "force_selection_n",
                             "force_engagement_n"]
    assert all(isinstance(c, np.ndarray) and c.dtype == np.float64 for c in columns.values())
    assert {len(c) for c in columns.values()} == {len(rec)}
    assert len(rec) == 41348 - 10  # the file's lines minus 9 metadata lines and the header
    assert np.all(np.diff(rec.time_s) > 0)
    assert rec.meta("gearbox") == "c635"
    assert ("rate_hz", "500") in rec.metadata
    assert rec.meta("no such key") is None


def test_a_recording_built_from_arrays_saves_and_reads_back_exactly(tmp_path):
    t = np.arange(200) * 0.002
    rec = gearshift.Recording(t, 0.001 * np.sin(t), 0.02 * np.cos(t), np.zeros(200),
                              np.linspace(-5, 5, 200), metadata={"gearbox": "mine"})
    path = tmp_path / "mine.csv"
    rec.save(path)
    back = gearshift.read_recording(path)
    for name, column in rec.columns().items():
        np.testing.assert_array_equal(back.columns()[name], column)
    assert back.meta("gearbox") == "mine"


def test_the_columns_are_copies_the_caller_may_change(data_dir):
    rec = gearshift.read_recording(data_dir / "recordings" / "c635-crossgate.csv")
    first = rec.time_s[0]
    t = rec.time_s
    t[0] = 1e9
    assert rec.time_s[0] == first


def test_saving_over_an_existing_file_needs_force(tmp_path):
    rec = gearshift.Recording([0.0, 0.1], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    path = tmp_path / "r.csv"
    path.write_text("mine\n")
    with pytest.raises(gearshift.InputError, match="exists") as error:
        rec.save(path)
    assert path.read_text() == "mine\n"
    assert error.value.where == "path"
    rec.save(path, force=True)
    assert len(gearshift.read_recording(path)) == 2


def test_columns_of_unequal_length_or_time_going_back_are_refused():
    with pytest.raises(gearshift.InputError):
        gearshift.Recording([0.0, 0.1, 0.2], [0.0] * 2, [0.0] * 3, [0.0] * 3, [0.0] * 3)
    with pytest.raises(gearshift.InputError, match="increasing"):
        gearshift.Recording([0.0, 0.2, 0.1], [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3)
    with pytest.raises(gearshift.InputError, match="selection_m"):
        gearshift.Recording([0.0, 0.1], ["a", "b"], [0.0] * 2, [0.0] * 2, [0.0] * 2)


def test_a_bad_recording_raises_the_message_the_cli_prints(tmp_path, data_dir):
    lines = (data_dir / "recordings" / "c635-static.csv").read_text().splitlines()[:40]
    lines[25] = lines[25].replace(lines[25].split(",")[4], "nan")
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(gearshift.InputError) as error:
        gearshift.read_recording(bad)
    assert str(error.value) == cli_error("validate", "--profile", "c635", "--recording", bad)
    assert str(error.value).startswith(f"{bad}:26: ")
    assert error.value.where.startswith(f"{bad}:26")
    assert isinstance(error.value, ValueError)


def test_a_missing_file_raises_naming_it(tmp_path):
    with pytest.raises(gearshift.InputError, match="missing.csv"):
        gearshift.read_recording(tmp_path / "missing.csv")
    with pytest.raises(gearshift.InputError, match="missing.csv"):
        gearshift.read_telemetry(tmp_path / "missing.csv")
    with pytest.raises(gearshift.InputError, match="missing.csv"):
        gearshift.read_csv(tmp_path / "missing.csv")


def test_read_csv_gives_every_column_by_name(tmp_path):
    path = tmp_path / "any.csv"
    path.write_text("# a comment\nx,y\n1,2\n3,4.5\n")
    assert {k: v.tolist() for k, v in gearshift.read_csv(path).items()} == {
        "x": [1.0, 3.0], "y": [2.0, 4.5]}
    path.write_text("x,y\n1,2\n3\n")
    with pytest.raises(gearshift.InputError, match=":3: "):
        gearshift.read_csv(path)


def test_a_telemetry_log_that_is_not_one_names_the_first_column_that_differs(data_dir):
    with pytest.raises(gearshift.InputError, match="c635-static.csv"):
        gearshift.read_telemetry(data_dir / "recordings" / "c635-static.csv")
