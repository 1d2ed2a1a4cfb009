"""Shared fixtures of the Python bindings' tests (docs/python.md).

Run by `make test-python`: PYTHONPATH holds the build tree's python/ directory
(the module), GEARSHIFT_CLI the CLI of the same tree, which the tests compare
the bindings with, and GEARSHIFT_SOURCE_DIR the repository (the shipped data).
"""
import json
import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("GEARSHIFT_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
CLI = pathlib.Path(os.environ.get("GEARSHIFT_CLI", SOURCE_DIR / "build" / "bin" / "gearshift"))


@pytest.fixture(scope="session")
def data_dir():
    return SOURCE_DIR / "data"


def run_cli(*args, expect=0):
    """Runs the CLI; returns (stdout, stderr). Fails unless it exits with `expect`."""
    done = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == expect, (
        f"gearshift {' '.join(map(str, args))}: exit {done.returncode}, expected {expect}\n"
        f"{done.stderr}")
    return done.stdout, done.stderr


def cli_json(*args):
    stdout, _ = run_cli(*args, "--json")
    return json.loads(stdout)


def cli_error(*args):
    """The one-line message the CLI prints for bad input (exit status 2)."""
    _, stderr = run_cli(*args, expect=2)
    lines = [line for line in stderr.splitlines() if line.startswith("gearshift: error: ")]
    assert len(lines) == 1, stderr
    return lines[0][len("gearshift: error: "):]
