#!/usr/bin/python3
"""Fuzzes every input the gearshift CLI reads and counts what went wrong.

For each input format (device preset, gearbox profile, shift pattern, gearbox
model, recording, telemetry log, CSV for `fit`, stability method, maneuver and
estimator specs, numeric options) it mutates the shipped files (or specs) and
runs the commands that read them, then the special files (a FIFO, /dev/zero,
/dev/null, a directory, a symlink to a FIFO, an empty file, 3 MiB of random
bytes, NUL bytes, /proc/self/status) in place of every file input. Each run
is judged:

  crash          killed by a signal, an exit status other than 0/1/2/130, or
                 "internal error" / a sanitizer report on stderr
  hang           still running after --timeout seconds (then killed)
  bad message    exit 2 without exactly one "gearshift: error:" line on
                 stderr (a one-line error naming what was wrong)
  half written   an output (or its .partial) left behind by a run that failed
  input changed  an input file differs after the run
  silent nothing `simulate` with a gearbox exited 0 (success) but commanded
                 less than 1 N at most

Mutations: a numeric value replaced by an extreme (±1e308, ±inf, nan, 0,
-1, 1e-300, 2^63-1, x1000, x-1), a line deleted, duplicated or swapped,
random bytes inserted, the file truncated; CSV cells likewise. The random
choices follow --seed: the same seed and build give the same cases.

    scripts/fuzz-inputs.py [--cli build/bin/gearshift] [--cases N] [--seed S]
                           [--timeout S] [--keep DIR] [--json]

Exit status 0 when no run crashed, hung, left a half-written output,
changed an input, printed a bad error message or reported success while
rendering nothing; 1 otherwise (the cases are listed).
"""
import argparse
import hashlib
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXTREMES = ["1e308", "-1e308", "inf", "-inf", "nan", "0", "0.0", "-1", "1e-300",
            "9223372036854775807", "-9223372036854775808", "1.5e101", "1e6", "-1e6"]


# ----------------------------------------------------------------- mutation

NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)(?![\w.])")


def mutate_number(text, rng):
    matches = list(NUMBER.finditer(text))
    if not matches:
        return text
    m = rng.choice(matches)
    choice = rng.random()
    if choice < 0.7:
        new = rng.choice(EXTREMES)
    else:
        try:
            value = float(m.group(0)) * rng.choice([1e3, -1.0, 1e-3, 1e12])
            new = repr(value)
        except ValueError:
            new = "1e308"
    return text[:m.start()] + new + text[m.end():]


def mutate_lines(text, rng):
    lines = text.split("\n")
    if len(lines) < 2:
        return text
    i = rng.randrange(len(lines))
    kind = rng.randrange(3)
    if kind == 0:
        del lines[i]
    elif kind == 1:
        lines.insert(i, lines[i])
    else:
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines)


def mutate_bytes(data, rng):
    data = bytearray(data)
    kind = rng.randrange(3)
    if kind == 0 and data:  # truncate
        return bytes(data[:rng.randrange(len(data))])
    if kind == 1:  # insert junk
        at = rng.randrange(len(data) + 1)
        junk = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 16)))
        return bytes(data[:at] + junk + data[at:])
    for _ in range(rng.randrange(1, 8)):  # flip bytes
        if data:
            data[rng.randrange(len(data))] = rng.randrange(256)
    return bytes(data)


def mutate_value(text, rng, csv):
    """A number in a value: a TOML `key = ...` line (not `version`, not in a
    comment) or a CSV data row, so that the range checks are what is tried."""
    lines = text.split("\n")
    if csv:
        rows = [k for k, line in enumerate(lines) if line[:1].isdigit() or line[:1] == "-"]
    else:
        rows = [k for k, line in enumerate(lines)
                if "=" in line.split("#", 1)[0] and not line.lstrip().startswith("version")
                and NUMBER.search(line.split("#", 1)[0])]
    if not rows:
        return mutate_number(text, rng)
    k = rng.choice(rows)
    value, hash_, comment = lines[k].partition("#")
    lines[k] = mutate_number(value, rng) + hash_ + comment
    return "\n".join(lines)


def mutate_text_file(data, rng, csv=False):
    """One to three mutations of a text input (TOML or CSV)."""
    text = data.decode("utf-8", errors="replace")
    for _ in range(rng.randrange(1, 4)):
        r = rng.random()
        if r < 0.6:
            text = mutate_value(text, rng, csv)
        elif r < 0.85:
            text = mutate_lines(text, rng)
        else:
            return mutate_bytes(text.encode(), rng)
    return text.encode()


def mutate_spec(spec, rng):
    """A method, estimator or maneuver spec with its numbers pushed around."""
    if rng.random() < 0.8:
        return mutate_number(spec, rng)
    return mutate_bytes(spec.encode(), rng).decode("utf-8", errors="replace").replace("\x00", "")


# ---------------------------------------------------------------- running

class Fuzzer:
    def __init__(self, args):
        self.cli = os.path.abspath(args.cli)
        self.timeout = args.timeout
        self.rng = random.Random(args.seed)
        self.work = args.keep or tempfile.mkdtemp(prefix="gearshift-fuzz-")
        os.makedirs(self.work, exist_ok=True)
        self.results = {}  # format -> counters
        self.failures = []
        self.case = 0

    def path(self, name):
        return os.path.join(self.work, name)

    def counters(self, fmt):
        return self.results.setdefault(fmt, {
            "runs": 0, "exit_0": 0, "exit_1": 0, "exit_2": 0, "exit_130": 0, "crash": 0,
            "hang": 0, "bad_message": 0, "half_written": 0, "input_changed": 0,
            "silent_nothing": 0})

    def run(self, fmt, argv, inputs=(), outputs=(), session=False, label=""):
        """Runs the CLI once and judges the run."""
        self.case += 1
        c = self.counters(fmt)
        c["runs"] += 1
        before = {p: digest(p) for p in inputs}
        for out in outputs:
            remove(out)
            remove(out + ".partial")
        problems = []
        started = time.monotonic()
        try:
            proc = subprocess.run([self.cli] + argv, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                  timeout=self.timeout, cwd=self.work)
            status = proc.returncode
            out = proc.stdout.decode("utf-8", errors="replace")
            err = proc.stderr.decode("utf-8", errors="replace")
        except subprocess.TimeoutExpired:
            status, out, err = None, "", ""
            problems.append("hang")
        elapsed = time.monotonic() - started
        if status is not None:
            if status < 0 or status not in (0, 1, 2, 130):
                problems.append("crash")
            elif "internal error" in err or "Sanitizer" in err or "runtime error:" in err:
                problems.append("crash")
            if status in (0, 1, 2, 130):
                c[f"exit_{status}"] += 1
            if status == 2:
                error_lines = [line for line in err.splitlines() if "error:" in line]
                if len(error_lines) != 1 or not error_lines[0].startswith("gearshift: error:"):
                    problems.append("bad_message")
            if status != 0:
                for o in outputs:
                    if os.path.lexists(o) or os.path.lexists(o + ".partial"):
                        problems.append("half_written")
                        break
            if session and status == 0:
                try:
                    summary = json.loads(out)
                    if summary.get("gearbox") and summary.get("max_knob_force_n", 0.0) < 1.0:
                        problems.append("silent_nothing")
                except ValueError:
                    problems.append("crash")  # success without its JSON
        for p, d in before.items():
            if digest(p) != d:
                problems.append("input_changed")
        for p in problems:
            c[p] += 1
        if problems:
            self.failures.append({"format": fmt, "label": label, "argv": argv, "status": status,
                                  "problems": sorted(set(problems)), "seconds": round(elapsed, 2),
                                  "stderr": err[-2000:] if status is not None else ""})

    # ------------------------------------------------------------ formats

    def write_case(self, name, data):
        path = self.path(name)
        with open(path, "wb") as f:
            f.write(data)
        return path

    def special_files(self):
        """Paths that are not regular files, or are but should be refused."""
        fifo = self.path("special-fifo")
        if not os.path.exists(fifo):
            os.mkfifo(fifo)
        link = self.path("special-link-to-fifo.toml")
        if not os.path.lexists(link):
            os.symlink(fifo, link)
        directory = self.path("special-directory.toml")
        os.makedirs(directory, exist_ok=True)
        rng = random.Random(7)
        specials = {
            "fifo": fifo,
            "symlink to a fifo": link,
            "directory": directory,
            "/dev/zero": "/dev/zero",
            "/dev/null": "/dev/null",
            "/proc/self/status": "/proc/self/status",
            "empty file": self.write_case("special-empty.toml", b""),
            "3 MiB of random bytes": self.write_case(
                "special-random.toml", bytes(rng.randrange(256) for _ in range(3 << 20))),
            "NUL bytes": self.write_case("special-nul.toml", b"\x00" * 4096),
        }
        return specials

    def commands(self):
        """For each file format: (seed files, is CSV, commands taking a path)."""
        out = self.path("out")
        return {
            "device preset": (
                [os.path.join(ROOT, "data/devices", f) for f in ("thesis-akd.toml", "thesis-dc.toml")],
                False,
                [lambda p: (["device", "show", p], [], False),
                 lambda p: (["simulate", "--device", p, "--gearbox", "c635", "--grip", "firm",
                             "--json"], [], True)]),
            "gearbox profile": (
                [os.path.join(ROOT, "data/gearboxes", f) for f in ("c635.toml", "c514.toml", "c510.toml")],
                False,
                [lambda p: (["gearbox", "check", p, "--device", "thesis-akd"], [], False),
                 lambda p: (["simulate", "--gearbox", p, "--grip", "firm", "--json"], [], True)]),
            "shift pattern": (
                [os.path.join(ROOT, "data/gearboxes", "c635.toml")],
                False,
                [lambda p: (["extract", self.recording, "--pattern", p, "--allow-missing",
                             "-o", out + ".toml"], [out + ".toml"], False)]),
            "gearbox model": (
                [os.path.join(ROOT, "data/models", f) for f in ("c635.toml", "c514.toml")],
                False,
                [lambda p: (["record", "--model", p, "--maneuver", "static:1", "-o",
                             out + ".csv"], [out + ".csv"], False)]),
            "recording": (
                [self.recording, self.crossgate],
                True,
                [lambda p: (["validate", "--profile", "c635", "--recording", p], [], False),
                 lambda p: (["extract", p, "--pattern", "c635", "--allow-missing", "-o",
                             out + ".toml"], [out + ".toml"], False),
                 lambda p: (["fit", p, "--x", "engagement_m", "--y", "force_engagement_n"], [],
                            False)]),
            "telemetry log": (
                [self.log],
                True,
                [lambda p: (["report", p, "-o", out + "-report", "--no-stability"],
                            [out + "-report"], False)]),
        }

    def prepare(self):
        """Small seed inputs, made by the CLI itself (fast to run on)."""
        self.recording = self.path("seed-static.csv")
        self.crossgate = self.path("seed-crossgate.csv")
        self.log = self.path("seed-log.csv")
        for argv in (["record", "--model", "c635", "--maneuver", "static:1;dynamic:2", "-o",
                      self.recording],
                     ["record", "--model", "c635", "--maneuver", "crossgate", "-o", self.crossgate],
                     ["simulate", "--gearbox", "c635", "--duration", "1.5", "--log", self.log,
                      "--fault-dump", "none"]):
            for p in argv:
                if p.startswith(self.work):
                    remove(p)
            subprocess.run([self.cli] + argv, check=True, stdout=subprocess.DEVNULL,
                           cwd=self.work)

    def fuzz_files(self, cases):
        specials = self.special_files()
        for fmt, (seeds, is_csv, commands) in self.commands().items():
            seed_data = [open(s, "rb").read() for s in seeds]
            for k in range(cases):
                data = mutate_text_file(self.rng.choice(seed_data), self.rng, csv=is_csv)
                suffix = ".csv" if is_csv else ".toml"
                path = self.write_case(f"case-{fmt.replace(' ', '-')}{suffix}", data)
                make = self.rng.choice(commands)
                argv, outputs, session = make(path)
                self.run(fmt, argv, inputs=[path], outputs=outputs, session=session,
                         label=f"mutation {k}")
            for name, path in specials.items():
                for make in commands:
                    argv, outputs, session = make(path)
                    self.run(fmt + " (special files)", argv, outputs=outputs, session=session,
                             label=name)

    def fuzz_specs(self, cases):
        methods = ["tdpa", "fixed:b=20", "adaptive:free=2,g0=40", "mbpa", "mmbpa", "none",
                   "tdpa:amax=200"]
        estimators = ["bd", "foaw-end:n=25", "foaw-best:n=20", "antispike+bd"]
        maneuvers = ["hold:1", "move:0.01,0.03:0.3", "sweep:engagement:0.02:1:2",
                     "push:engagement:20:0.2", "press:engagement:20:0.5:1:10", "sequence:N,1,2,N"]
        options = [("--rate", "1000"), ("--duration", "2"), ("--shift-speed", "0.5"),
                   ("--seed", "3")]
        for k in range(cases):
            spec = mutate_spec(self.rng.choice(methods), self.rng)
            self.run("stability method spec", ["simulate", "--gearbox", "c635", "--grip", "firm",
                                                "--method", spec, "--json"],
                     session=True, label=spec)
            spec = mutate_spec(self.rng.choice(estimators), self.rng)
            self.run("estimator spec", ["simulate", "--gearbox", "c635", "--grip", "firm",
                                        "--estimator", spec, "--json"],
                     session=True, label=spec)
            spec = mutate_spec(self.rng.choice(maneuvers), self.rng)
            self.run("maneuver spec", ["simulate", "--maneuver", spec, "--json",
                                       "--duration", "3"], label=spec)
            name, value = self.rng.choice(options)
            value = mutate_spec(value, self.rng)
            self.run("numeric option", ["simulate", "--gearbox", "c635", "--grip", "firm",
                                        name, value, "--json"], session=True,
                     label=f"{name} {value}")


def digest(path):
    try:
        if os.path.isfile(path):
            with open(path, "rb") as f:
                return hashlib.sha256(f.read()).hexdigest()
    except OSError:
        pass
    return None


def remove(path):
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.lexists(path):
        os.remove(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cli", default=os.path.join(ROOT, "build/bin/gearshift"))
    parser.add_argument("--cases", type=int, default=100, help="mutations per format")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=20.0)
    parser.add_argument("--keep", help="work in this folder and keep it")
    parser.add_argument("--json", action="store_true", help="print the counts as JSON")
    args = parser.parse_args()
    fuzzer = Fuzzer(args)
    started = time.monotonic()
    try:
        fuzzer.prepare()
        fuzzer.fuzz_files(args.cases)
        fuzzer.fuzz_specs(args.cases)
    finally:
        if not args.keep:
            shutil.rmtree(fuzzer.work, ignore_errors=True)
    totals = {}
    for c in fuzzer.results.values():
        for k, v in c.items():
            totals[k] = totals.get(k, 0) + v
    if args.json:
        print(json.dumps({"seed": args.seed, "cases_per_format": args.cases,
                          "formats": fuzzer.results, "total": totals,
                          "failures": fuzzer.failures}, indent=2))
    else:
        keys = ["runs", "exit_0", "exit_1", "exit_2", "crash", "hang", "bad_message",
                "half_written", "input_changed", "silent_nothing"]
        print(f"fuzz-inputs: seed {args.seed}, {args.cases} mutations per format, "
              f"{time.monotonic() - started:.0f} s")
        print("| input | " + " | ".join(keys) + " |")
        print("|---|" + "---|" * len(keys))
        for fmt, c in fuzzer.results.items():
            print(f"| {fmt} | " + " | ".join(str(c[k]) for k in keys) + " |")
        print("| **total** | " + " | ".join(str(totals.get(k, 0)) for k in keys) + " |")
        for f in fuzzer.failures[:50]:
            print(f"FAIL {f['format']} [{f['label']}]: {', '.join(f['problems'])} "
                  f"(exit {f['status']}): gearshift {' '.join(f['argv'])}")
            if f["stderr"]:
                print("   " + f["stderr"].strip().replace("\n", "\n   ")[:600])
    bad = sum(totals.get(k, 0) for k in ("crash", "hang", "bad_message", "half_written",
                                         "input_changed", "silent_nothing"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
