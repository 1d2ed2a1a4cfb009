"""The pages' examples run as written: the Python session of docs/python.md
and the walkthrough of docs/pipeline.md."""
import os
import re
import subprocess
import textwrap

import numpy as np

import gearshift
from conftest import CLI, SOURCE_DIR


def test_the_first_session_of_docs_python_md_runs_verbatim(tmp_path, capsys):
    page = (SOURCE_DIR / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", page, flags=re.S)
    assert blocks, "docs/python.md has no python block"
    # Its paths are the repository's: run it where data/ is, writing nowhere in the repository.
    (tmp_path / "data").symlink_to(SOURCE_DIR / "data")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(blocks[0], "docs/python.md", "exec"), {})
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == "41338 c635 82.674"  # the comment on that line of the page
    assert (tmp_path / "c635-extracted.toml").is_file()


def test_the_pipeline_walkthrough_runs_verbatim_in_an_empty_directory(tmp_path):
    """Every `sh` block of docs/pipeline.md, in order, as one script in an empty
    directory, with the CLI under test first on the PATH and nothing of the
    repository at hand."""
    page = (SOURCE_DIR / "docs" / "pipeline.md").read_text()
    blocks = [textwrap.dedent(b) for b in re.findall(r"^ *```sh\n(.*?)^ *```", page,
                                                       flags=re.S | re.M)]
    assert len(blocks) >= 7, "docs/pipeline.md has fewer command blocks than steps"
    script = "set -euo pipefail\n" + "\n".join(blocks)
    env = dict(os.environ, PATH=f"{CLI.parent}{os.pathsep}{os.environ['PATH']}")
    done = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=600, check=False)
    assert done.returncode == 0, f"{done.stderr[-3000:]}"
    work = tmp_path / "gearshift-pipeline"
    # Step 1 gives the shipped recordings' samples, which the pages' figures describe.
    for kind in ("static", "dynamic", "crossgate"):
        made = gearshift.read_recording(work / f"c635-{kind}.csv")
        shipped = gearshift.read_recording(SOURCE_DIR / "data" / "recordings" / f"c635-{kind}.csv")
        for name, column in shipped.columns().items():
            np.testing.assert_array_equal(made.columns()[name], column, err_msg=f"{kind} {name}")
    extracted = gearshift.load_gearbox(work / "c635-extracted.toml")
    assert gearshift.load_gearbox(work / "c635-dynamic.toml").name == extracted.name
    log = gearshift.read_telemetry(work / "c635-session.csv")
    assert log.meta("gearbox_fingerprint") == extracted.fingerprint
    assert (work / "c635-report" / "report.html").stat().st_size > 0


def _help(*command):
    done = subprocess.run([str(CLI), *command, "--help"], capture_output=True, text=True,
                          timeout=60, check=True)
    return done.stdout


def _subcommands(help_text):
    names = []
    if "\nSubcommands:\n" in help_text:
        for line in help_text.split("\nSubcommands:\n", 1)[1].splitlines():
            if not line.startswith("  "):
                break
            names.append(line.split()[0])
    return names


def _options(help_text):
    """The options a help text lists, each as the set of its names (-o and
    --output; --wait-for-knob and --no-wait-for-knob), --help aside."""
    section = help_text.split("\nOptions:\n", 1)[1] if "\nOptions:\n" in help_text else ""
    section = section.split("\nSubcommands:\n", 1)[0]
    options = []
    for names in re.findall(r"^  (-[-\w,]+)", section, flags=re.M):
        aliases = {n.split("{")[0] for n in names.split(",")}
        if not aliases & {"-h", "--help", "--version"}:
            options.append(aliases)
    return options


def test_the_readme_synopsis_names_every_command_and_every_option():
    """Every command of the CLI (each leaf of `--help`'s tree) has an entry in
    the README's synopsis ("The command line"), and the entry names each of
    its long options."""
    readme = (SOURCE_DIR / "README.md").read_text()
    block = readme.split("## The command line\n", 1)[1].split("```\n", 1)[1].split("```", 1)[0]
    entries = []
    for line in block.splitlines():
        if line.startswith("gearshift "):
            entries.append(line)
        elif entries and line.startswith(" "):
            entries[-1] += " " + line.strip()
    queue = [[]]
    missing = []
    leaves = 0
    while queue:
        command = queue.pop()
        text = _help(*command)
        subs = _subcommands(text)
        if subs:
            queue.extend(command + [s] for s in subs)
            continue
        leaves += 1
        prefix = "gearshift " + " ".join(command)
        mine = [e for e in entries if e == prefix or e.startswith(prefix + " ")]
        if not mine:
            missing.append(f"{prefix}: no entry")
            continue
        named = set(re.findall(r"(?<![\w-])--?[a-z0-9][a-z0-9-]*", " ".join(mine)))
        for aliases in _options(text):
            if not aliases & named:
                missing.append(f"{prefix}: {'/'.join(sorted(aliases))}")
    assert leaves >= 25
    assert not missing, "README synopsis lacks:\n" + "\n".join(missing)
