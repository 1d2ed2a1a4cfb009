#!/usr/bin/env bash
# The translation units `make lint` gives clang-tidy: every library, CLI and Python module
# source as the build compiles it, i.e. the unity batches of the release
# tree's compile_commands.json (CMake's unity build) and the sources compiled
# alone; not the tests, the benchmarks or the generated sources (embedded
# files, written only when the tree is built). One path per line.
set -euo pipefail
build=${1:-build}
python3 - "$build/compile_commands.json" <<'PY'
import json, os, sys
root = os.path.dirname(os.path.abspath(sys.argv[1]))
for entry in json.load(open(sys.argv[1])):
    path = os.path.relpath(entry["file"], os.path.dirname(root))
    parts = path.split(os.sep)
    if parts[0] in ("src", "app", "python"):
        print(path)
    elif (parts[0] == os.path.basename(root) and len(parts) > 1 and parts[1] in ("src", "app")
          and "Unity" in parts):
        print(path)
PY
