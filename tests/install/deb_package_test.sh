#!/usr/bin/env bash
# `cpack -G DEB` of the build (cmake/packaging.cmake): grasp_<version>_<arch>.deb holds grasp-server and
# grasp-client, and nothing of the C++ development files; it depends on the libraries they link;
# its binaries, unpacked, run.
#   tests/install/deb_package_test.sh BUILD_DIR
set -euo pipefail
build=$(realpath "$1")
work=$build/deb-test
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" >"$work/cpack.log" 2>&1) \
  || { cat "$work/cpack.log"; fail "cpack -G DEB failed"; }
debs=("$work"/out/grasp_*.deb)
[[ ${#debs[@]} -eq 1 && -f ${debs[0]} ]] || { ls -R "$work/out"; fail "expected one grasp_*.deb"; }
deb=${debs[0]}
echo "$(basename "$deb"): $(stat -c %s "$deb") bytes"

contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/grasp-server ./usr/bin/grasp-client; do
  grep -q " $f\$" <<<"$contents" || { echo "$contents"; fail "$f not in the package"; }
done
! grep -q -e '/include/' -e '\.a$' -e '/cmake/' <<<"$contents" || { echo "$contents"; fail "development files in the package"; }

[[ $(dpkg-deb -f "$deb" Package) == grasp ]] || fail "package name is not grasp"
[[ -n $(dpkg-deb -f "$deb" Maintainer) ]] || fail "no Maintainer"
description=$(dpkg-deb -f "$deb" Description)
[[ $(wc -l <<<"$description") -gt 1 && $description == *grasp-server* ]] || fail "no summary and description: $description"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
[[ -n $depends ]] || fail "no Depends"
for lib in 'libgrpc++1.51' libprotobuf libcpp-httplib libc6; do
  grep -q "$lib" <<<"$depends" || fail "Depends does not name $lib"
done
[[ $(dpkg-deb -f "$deb" Recommends) == *libjs-three* ]] || fail "Recommends does not name libjs-three (the viewer's three.js)"

dpkg-deb -x "$deb" "$work/root"
if command -v file >/dev/null; then
  file "$work/root/usr/bin/grasp-server" | grep -q ', stripped' || fail "the packaged grasp-server is not stripped"
fi
"$work/root/usr/bin/grasp-server" --help >/dev/null || fail "the packaged grasp-server does not run"
"$work/root/usr/bin/grasp-client" --help >/dev/null || fail "the packaged grasp-client does not run"
echo "PASS: $(basename "$deb") holds the two binaries, which run, and depends on what they link"
