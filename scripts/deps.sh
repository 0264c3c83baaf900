#!/usr/bin/env bash
# Installs the Debian packages shellspace needs, if any is missing. Sourced by
# setup.sh and test.sh; safe to run again (does nothing when all are present).
set -euo pipefail
SHELLSPACE_PACKAGES=(
  build-essential cmake
  libceres-dev libeigen3-dev libsuitesparse-dev libgoogle-glog-dev libopenblas-dev
  libgtest-dev libbenchmark-dev
  libcgal-dev libcli11-dev nlohmann-json3-dev
  doxygen
  time  # /usr/bin/time -v: peak memory in scripts/performance.sh
  libspectra-dev
  python3-matplotlib python3-pil libjs-three chromium  # shellspace render (and the gallery's palettes), its browser test
  dpkg-dev help2man  # the .deb (dpkg-shlibdeps) and the man page
  python3-dev pybind11-dev python3-numpy python3-pytest python3-meshio  # the Python module, its tests and examples
  libopenmpi-dev openmpi-bin  # mpirun -np N shellspace ... (docs/scaling.md)
)
missing=()
for p in "${SHELLSPACE_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "shellspace: installing missing packages: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
