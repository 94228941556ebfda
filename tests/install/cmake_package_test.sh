#!/usr/bin/env bash
# install.cmake_package: `cmake --install` of the built tree into a scratch prefix P gives the
# layout docs/operations.md promises, both binaries report project(VERSION) and the commit,
# examples/ configures, builds and runs as a project of its own against P alone through
# find_package(armbench) (and against the build tree, exported), and every installed header
# compiles so (all_headers/). Usage: BUILD SOURCE VERSION LIBDIR (CMAKE_INSTALL_LIBDIR).
set -euo pipefail
build=$1 source=$2 version=$3 libdir=$4
source "$(dirname "$0")/version_text.sh"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
prefix=$scratch/prefix

cmake --install "$build" --prefix "$prefix" >"$scratch/install.log"
failed=0
for f in bin/armbench bin/armbench-server \
         share/armbench/models/panda.urdf share/armbench/models/ur5.urdf \
         include/armbench/sim/simulation.h include/armbench/base/field_path.h \
         include/armbench/client/figures/plots.h include/armbench/armbench/v1/armbench.pb.h \
         include/armbench/armbench/v1/armbench.grpc.pb.h include/armbench/armbench/v1/armbench.proto \
         "$libdir/libarmbench_sim.a" "$libdir/libarmbench_server.a" \
         "$libdir/cmake/armbench/armbench-config.cmake" \
         "$libdir/cmake/armbench/armbench-config-version.cmake" \
         "$libdir/cmake/armbench/armbench-targets.cmake"; do
  [ -e "$prefix/$f" ] || { echo "FAIL: not installed: $f"; failed=1; }
done
# Only what the package says: no service files outside the Debian package, no Python folder
# among the headers.
for f in etc lib/systemd include/armbench/client/python; do
  [ ! -e "$prefix/$f" ] || { echo "FAIL: installed, but should not be: $f"; failed=1; }
done
for model in panda.urdf ur5.urdf; do
  cmp -s "$source/models/$model" "$prefix/share/armbench/models/$model" \
    || { echo "FAIL: share/armbench/models/$model differs from models/$model"; failed=1; }
done
[ "$failed" -eq 0 ] || exit 1
echo "ok: the layout ($(find "$prefix" -type f | wc -l) files)"

expected=$(expected_version_text "$source" "$version")
check_version "$prefix/bin/armbench" "$expected"
check_version "$prefix/bin/armbench-server" "$expected"

# examples/ on its own, seeing the prefix and the system only.
cmake -S "$source/examples" -B "$scratch/examples" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >"$scratch/configure.log" \
  || { cat "$scratch/configure.log"; exit 1; }
cmake --build "$scratch/examples" -j 2 >"$scratch/build.log" || { cat "$scratch/build.log"; exit 1; }
# Its compile and link lines name the prefix, never the build tree.
flags=$scratch/examples/CMakeFiles/armbench_example.dir
if grep -F -- "$build" "$scratch/examples/compile_commands.json" "$flags/link.txt"; then
  echo "FAIL: the example's compile or link line names the build tree $build"
  exit 1
fi
grep -qF -- "$prefix/include/armbench" "$scratch/examples/compile_commands.json" \
  || { echo "FAIL: the example is not compiled with $prefix/include/armbench"; exit 1; }
grep -qF -- "$prefix/$libdir/libarmbench_sim.a" "$flags/link.txt" \
  || { echo "FAIL: the example does not link $prefix/$libdir/libarmbench_sim.a"; exit 1; }
echo "ok: examples/ built against $prefix"

# The build tree is a package too (export()): examples/ builds against it uninstalled.
cmake -S "$source/examples" -B "$scratch/examples-build-tree" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$build" >"$scratch/configure.log" || { cat "$scratch/configure.log"; exit 1; }
cmake --build "$scratch/examples-build-tree" -j 2 >"$scratch/build.log" \
  || { cat "$scratch/build.log"; exit 1; }
grep -qxF "armbench_DIR:PATH=$build" "$scratch/examples-build-tree/CMakeCache.txt" \
  || { echo "FAIL: examples/ did not find armbench in the build tree $build"; exit 1; }
echo "ok: examples/ built against the build tree"

# Every installed header compiles against the package.
cmake -S "$(dirname "$0")/all_headers" -B "$scratch/all_headers" -DCMAKE_PREFIX_PATH="$prefix" \
      >"$scratch/configure.log" || { cat "$scratch/configure.log"; exit 1; }
grep -F "installed headers" "$scratch/configure.log"
cmake --build "$scratch/all_headers" >"$scratch/build.log" || { cat "$scratch/build.log"; exit 1; }
echo "ok: every installed header compiles against $prefix"

# A short run of the paper's arm study: three laws, each ran to its end.
out=$("$scratch/examples/armbench_example" paper-arm3 0.5)
echo "$out"
grep -qE '^end +completed +completed +completed$' <<<"$out" \
  || { echo "FAIL: the example's three runs did not all complete"; exit 1; }
