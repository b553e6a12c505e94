#!/usr/bin/env bash
# ctest install.outside_project: installs the build tree into a temporary prefix, then builds
# examples/render_frame.cpp as an outside project against it, once through find_package(holo)
# and once through pkg-config, and runs both; imports the installed Python module when built.
# Usage: scripts/test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
for f in bin/holo include/holo/holo.h; do
  [[ -e $prefix/$f ]] || { echo "test_install: $prefix/$f missing" >&2; exit 1; }
done
ls "$prefix"/lib*/libholo.so* "$prefix"/lib*/cmake/holo/holoConfig.cmake "$prefix"/lib*/pkgconfig/holo.pc >/dev/null

generator=()
if command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S "$source/examples/installed" -B "$tmp/outside" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$tmp/outside" >/dev/null
"$tmp/outside/render_frame"

pcdir=$(dirname "$(ls "$prefix"/lib*/pkgconfig/holo.pc)")
libdir=$(PKG_CONFIG_PATH=$pcdir pkg-config --variable=libdir holo)
# shellcheck disable=SC2046
c++ -std=c++17 -O1 "$source/examples/render_frame.cpp" -o "$tmp/render_frame_pc" \
  $(PKG_CONFIG_PATH=$pcdir pkg-config --cflags --libs holo) -Wl,-rpath,"$libdir"
"$tmp/render_frame_pc" >/dev/null
"$prefix/bin/holo" --version

python=/usr/bin/python3
if ls "$prefix"/lib/python3/dist-packages/holo/_holo*.so >/dev/null 2>&1; then
  PYTHONPATH=$prefix/lib/python3/dist-packages $python -c \
    "import holo; c = holo.Config({'slm.width': 64, 'slm.height': 48}); print('python', holo.__version__, c['slm.width'])"
fi
echo "test_install: ok ($prefix)"
