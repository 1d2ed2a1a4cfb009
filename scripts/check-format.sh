#!/usr/bin/env bash
# Fails when a tracked C++ file differs from what clang-format (config in
# .clang-format) would write, and names the files. The files go to
# clang-format in batches, one batch per core (one process per file took
# 24 s of make test's 2-core CI budget); the batches' diagnostics name the
# files.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
jobs=$(nproc)
per_batch=$(((${#files[@]} + jobs - 1) / jobs))
diagnostics=$(printf '%s\n' "${files[@]}" |
  xargs -r -P "$jobs" -n "$((per_batch > 0 ? per_batch : 1))" \
    clang-format --dry-run --Werror 2>&1 >/dev/null || true)
mapfile -t unformatted < <(sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: .*/\1/p' <<<"$diagnostics" |
  sort -u)
if [[ ${#unformatted[@]} -gt 0 ]]; then
  echo "check-format: ${#unformatted[@]} file(s) need clang-format (run 'make format'):" >&2
  printf '  %s\n' "${unformatted[@]}" >&2
  exit 1
fi
if [[ -n "$diagnostics" ]]; then
  # clang-format failed without a formatting diagnostic (a missing file, a
  # bad .clang-format): say what it said rather than pass.
  echo "check-format: clang-format failed:" >&2
  printf '%s\n' "$diagnostics" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
