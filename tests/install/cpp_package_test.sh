#!/usr/bin/env bash
# The installed C++ package as a pipeline uses it (docs/cpp.md): `cmake --install` of the build into a
# fresh prefix, examples/cpp-consumer configured against that prefix alone (find_package(grasp
# CONFIG)) and built, then run against the installed grasp-server; it must print a prediction.
#   tests/install/cpp_package_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(realpath "$1")
source=$(realpath "$2")
# In the build tree, at a fixed path, so that ccache (CCACHE_BASEDIR) finds the consumer's object.
work=$build/install-test
prefix=$work/prefix
rm -rf "$work"
mkdir -p "$work"
server_pid=
cleanup() {
  if [[ -n $server_pid ]]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in bin/grasp-server bin/grasp-client lib/cmake/grasp/grasp-config.cmake \
         lib/cmake/grasp/grasp-config-version.cmake lib/cmake/grasp/grasp-targets.cmake \
         lib/libgrasp_client.a lib/libgrasp_proto.a include/grasp/client/grasp_client.h \
         include/grasp/v1/grasp_service.grpc.pb.h include/grasp/v1/types.pb.h; do
  [[ -e $prefix/$f ]] || fail "cmake --install did not install $f"
done

# The consumer is copied out of the source tree, and nothing of the source or build tree but the
# prefix may be on its include path.
cp -r "$source/examples/cpp-consumer" "$work/consumer-src"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$work/consumer-src" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_EXPORT_COMPILE_COMMANDS=ON "${launcher[@]}" >"$work/configure.log" \
  || { cat "$work/configure.log"; fail "the consumer did not configure against $prefix"; }
cmake --build "$work/consumer" >"$work/build.log" 2>&1 || { cat "$work/build.log"; fail "the consumer did not build"; }
includes=$(grep -o -e '-I *[^ "]*' -e '-isystem *[^ "]*' "$work/consumer/compile_commands.json" \
           | sed -E 's/^-(I|isystem) *//' | sort -u)
[[ -n $includes ]] || fail "no include directory on the consumer's command line"
while read -r dir; do
  case $dir in
    "$prefix"/*) ;;
    "$source"*|"$build"*) fail "the consumer's include path has $dir, outside the installed prefix" ;;
  esac
done <<<"$includes"
grep -q -- "$prefix/include" <<<"$includes" || fail "the consumer does not include $prefix/include"

"$prefix/bin/grasp-server" --address 127.0.0.1:0 --port-file "$work/port" --metrics-address "" --http-address "" \
  --log-level warn &
server_pid=$!
for _ in $(seq 100); do
  [[ -s $work/port ]] && break
  kill -0 "$server_pid" 2>/dev/null || fail "the installed grasp-server exited"
  sleep 0.1
done
[[ -s $work/port ]] || fail "the installed grasp-server wrote no --port-file in 10 s"
port=$(cat "$work/port")

out=$("$work/consumer/grasp-consumer" "127.0.0.1:$port") || { echo "$out"; fail "grasp-consumer failed"; }
grep -v '^[ {}]' <<<"$out" || true  # the forces and cost, not the JSON
grep -q '^FINGER_THUMB force (N): ' <<<"$out" || fail "no thumb force in the consumer's output"
grep -q '"solverStatus": "SOLVER_STATUS_CONVERGED"' <<<"$out" || fail "no converged prediction"
# The installed command line answers too.
"$prefix/bin/grasp-client" --address "127.0.0.1:$port" health >/dev/null || fail "installed grasp-client health failed"
echo "PASS: the installed package built a consumer that got a prediction from the installed server"
