#!/usr/bin/env bash
# Installs the Debian packages holo needs, only those missing. Idempotent, non-interactive.
# Usage: scripts/install-deps.sh [--test] [--vulkan]
#   --test    adds what the test suite uses (OpenMPI included: holo batch under mpirun)
#   --vulkan  adds the Vulkan backend's build (loader, glslang, SPIR-V tools, validation layers)
#             and, from bookworm-backports, Mesa's lavapipe driver and VkFFT (docs/gpu.md)
set -euo pipefail

withTest=0
withVulkan=0
for arg in "$@"; do
  case "$arg" in
    --test) withTest=1 ;;
    --vulkan) withVulkan=1 ;;
    *) echo "install-deps: unknown option '$arg' (use --test and/or --vulkan)" >&2; exit 2 ;;
  esac
done

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

packages=(
  build-essential cmake ninja-build pkg-config git
  libfftw3-dev libtbb-dev libpng-dev libcli11-dev libtomlplusplus-dev libfmt-dev
  libhwy-dev libgtest-dev libgmock-dev libbenchmark-dev
  libembree-dev libassimp-dev
  nlohmann-json3-dev libopenexr-dev  # JSON files; the EXR writer
  libglfw3-dev libimgui-dev libepoxy-dev libgl-dev  # holo view and holo slm
  python3-matplotlib  # holo eval's plots and image grids (scripts/plot_eval.py); optional at run time
  python3-dev python3-numpy pybind11-dev python3-pybind11  # the Python module (docs/python.md)
)
if [[ $withTest -eq 1 ]]; then
  # xvfb, Mesa's software OpenGL and xauth (for xvfb-run): the viewer's window tests.
  packages+=(python3 python3-numpy assimp-testmodels xvfb xauth libgl1-mesa-dri)
  # pytest: the Python module's tests (python/tests, run by ctest).
  packages+=(python3-pytest)
  # OpenMPI: holo batch's MPI run and its tests (mpirun -np 2 and 3 on loopback).
  packages+=(libopenmpi-dev openmpi-bin)
  # clang 14 and libFuzzer: the parsers' fuzz targets (scripts/fuzz.sh, CI).
  packages+=(clang-14 libfuzzer-14-dev)
fi

if [[ $withVulkan -eq 1 ]]; then
  # vulkan-tools gives vulkaninfo, to check that lavapipe is seen.
  packages+=(libvulkan-dev glslang-tools glslang-dev spirv-tools vulkan-validationlayers vulkan-tools)
fi
# From bookworm-backports: bookworm's VkFFT 1.2.26 does not compile against glslang 12, and
# Mesa 25's lavapipe gives Vulkan 1.4 with ray queries (docs/gpu.md).
backportPackages=()
if [[ $withVulkan -eq 1 ]]; then backportPackages=(mesa-vulkan-drivers libvkfft-dev); fi

IsInstalled() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

# Adds bookworm-backports the Debian way: a deb822 file beside debian.sources that copies the
# URIs and Signed-By of its bookworm entry, read here at install time, so that no mirror's
# name is written into the project.
AddBackports() {
  local target=/etc/apt/sources.list.d/bookworm-backports.sources
  if [[ -f $target ]] || grep -rqs 'bookworm-backports' /etc/apt/sources.list /etc/apt/sources.list.d/; then
    return 1
  fi
  local base=/etc/apt/sources.list.d/debian.sources
  if [[ ! -f $base ]]; then
    echo "install-deps: $base not found: add bookworm-backports to apt's sources by hand" >&2
    exit 2
  fi
  # The first stanza whose Suites list "bookworm" itself.
  local entry
  entry=$(awk 'BEGIN { RS = ""; FS = "\n" }
    { suite = 0; uris = ""; key = ""
      for (i = 1; i <= NF; i++) {
        if ($i ~ /^Suites:/ && (" " substr($i, 8) " ") ~ /[ \t]bookworm[ \t]/) suite = 1
        if ($i ~ /^URIs:/) uris = $i
        if ($i ~ /^Signed-By:/) key = $i
      }
      if (suite && uris != "") { print uris; if (key != "") print key; exit } }' "$base")
  if [[ -z $entry ]]; then
    echo "install-deps: no bookworm entry in $base: add bookworm-backports to apt's sources by hand" >&2
    exit 2
  fi
  echo "install-deps: adding bookworm-backports ($target)"
  printf 'Types: deb\n%s\nSuites: bookworm-backports\nComponents: main\n' "$entry" | $SUDO tee "$target" >/dev/null
  return 0
}

missing=()
for p in "${packages[@]}"; do
  if ! IsInstalled "$p"; then missing+=("$p"); fi
done
missingBackports=()
for p in "${backportPackages[@]}"; do
  if ! IsInstalled "$p"; then missingBackports+=("$p"); fi
done

if [[ ${#missing[@]} -eq 0 && ${#missingBackports[@]} -eq 0 ]]; then
  echo "install-deps: all $(( ${#packages[@]} + ${#backportPackages[@]} )) packages present"
  exit 0
fi

updated=0
if [[ ${#missingBackports[@]} -gt 0 ]] && AddBackports; then :; fi
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq; updated=1
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
if [[ ${#missingBackports[@]} -gt 0 ]]; then
  # Mesa 25 from backports upgrades the rest of the Mesa stack with it (GL, EGL, GBM, DRM).
  echo "install-deps: installing from bookworm-backports ${missingBackports[*]}"
  if [[ $updated -eq 0 ]]; then $SUDO apt-get update -qq; fi
  $SUDO apt-get install -y -qq --no-install-recommends -t bookworm-backports "${missingBackports[@]}"
fi
