#!/usr/bin/env bash
# gearshift as a dependency of someone else's project (make test runs this):
#   1. `cmake --install` of the optimized tree into a temporary prefix;
#   2. tests/consumer built against it with find_package(gearshift), under
#      its own strict flags (-Wold-style-cast as an error) and release flags,
#      and run (a short session on the simulated lever);
#   3. the same program built with pkg-config's flags alone, and run;
#   4. the installed Python module imported from the prefix alone, and used
#      (a profile loaded, a curve fitted);
#   5. gearshift as a subproject (add_subdirectory) of that project,
#      configured only: it must leave the parent's release flags alone and
#      define neither the CLI nor the tests.
# Usage: scripts/test-consumer.sh [BUILD_DIR]   (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" >/dev/null
for f in include/gearshift/session/simulation_session.hpp lib/cmake/gearshift/gearshiftConfig.cmake \
         lib/pkgconfig/gearshift.pc lib/libgearshift_session.a bin/gearshift; do
  [[ -e $prefix/$f ]] || { echo "test-consumer: the install tree lacks $f" >&2; exit 1; }
done

release_flags="-O1 -DNDEBUG -DCONSUMER_RELEASE_FLAGS"
cmake -S "$root/tests/consumer" -B "$work/find-package" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=$release_flags" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/find-package" >/dev/null
"$work/find-package/consumer"

python_dir=$(find "$prefix/lib" -path '*/dist-packages/gearshift*.so' -printf '%h\n' | head -n 1)
[[ -n $python_dir ]] || { echo "test-consumer: the install tree lacks the Python module" >&2; exit 1; }
(cd "$work" && PYTHONPATH=$python_dir PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 - "$prefix" <<'PY'
import sys
import gearshift
assert gearshift.__file__.startswith(sys.argv[1]), gearshift.__file__
box = gearshift.load_gearbox("c635")
fit = gearshift.fit([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 1.0], segments=2)
assert fit["chosen_segments"] == 2 and abs(fit["fits"][0]["sse"]) < 1e-18, fit
print(f"test-consumer: python: gearshift {gearshift.__version__} from the prefix, {box.name} with "
      f"{len(box.gears)} gears")
PY
)

PKG_CONFIG_PATH=$prefix/lib/pkgconfig
export PKG_CONFIG_PATH
# shellcheck disable=SC2046 # pkg-config's output is a list of flags
c++ -Wall -Wextra -Wold-style-cast -Werror $release_flags "$root/tests/consumer/main.cpp" \
  -o "$work/pkg-config-consumer" $(pkg-config --cflags --libs gearshift)
"$work/pkg-config-consumer"

cmake -S "$root/tests/consumer" -B "$work/subproject" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=$release_flags" -DGEARSHIFT_SOURCE_DIR="$root" \
  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
# The consumer's own file compiles with its flags and none of gearshift's
# warnings (its compile command, from the configured tree: building it would
# build all of gearshift's libraries first).
/usr/bin/python3 - "$work/subproject/compile_commands.json" <<'PY'
import json, sys
for entry in json.load(open(sys.argv[1])):
    if entry["file"].endswith("tests/consumer/main.cpp"):
        leaked = [f for f in ("-Wpedantic", "-Wshadow", "-Wnon-virtual-dtor") if f in entry["command"]]
        if leaked:
            sys.exit(f"test-consumer: gearshift's warnings reach the parent's code: {leaked}")
        if "-DCONSUMER_RELEASE_FLAGS" not in entry["command"]:
            sys.exit("test-consumer: the parent's release flags are not on its own file")
        break
else:
    sys.exit("test-consumer: the subproject build has no consumer main.cpp")
PY
echo "test-consumer: find_package, pkg-config, Python and add_subdirectory consumers pass"
