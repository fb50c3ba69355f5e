#!/usr/bin/env bash
# Installs what StalkLab's build and tests need from Debian's packages. Idempotent; runs as root without sudo.
#   bash scripts/setup.sh          # build + test dependencies
#   WITH_PEERS=1 bash scripts/setup.sh   # also Yade and LAMMPS for the peer benchmark (bench/peers)
#   WITH_VIDEO=1 bash scripts/setup.sh   # also ffmpeg, for the mp4 of --frames runs (frames are PNG without it)
# Also Slurm and munge (for the Slurm engine's test), where apt can install them.
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config
      libeigen3-dev libbullet-dev libassimp-dev libosmesa6-dev libpng-dev
      nlohmann-json3-dev libtomlplusplus-dev libcli11-dev libgtest-dev libbenchmark-dev
      libboost-dev libnlopt-cxx-dev gnuplot-nox python3-numpy
      pybind11-dev python3-dev)
[ "${WITH_PEERS:-0}" = 1 ] && pkgs+=(yade lammps openmpi-bin)
[ "${WITH_VIDEO:-0}" = 1 ] && pkgs+=(ffmpeg)
# The Slurm engine's test (tests/apps/test_slurm_cluster.cpp) starts a one-node cluster from these
# (scripts/slurm-local.sh). Optional-safe: if they cannot be installed, setup goes on and that test fails saying so.
slurm_pkgs=(slurmctld slurmd slurm-client munge)
not_installed() {
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}
mapfile -t missing < <(not_installed "${pkgs[@]}")
mapfile -t missing_slurm < <(not_installed "${slurm_pkgs[@]}")
if [ ${#missing[@]} -eq 0 ] && [ ${#missing_slurm[@]} -eq 0 ]; then
  echo "setup: all $(( ${#pkgs[@]} + ${#slurm_pkgs[@]} )) packages already installed"
  exit 0
fi
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"
fi
if [ ${#missing_slurm[@]} -gt 0 ]; then
  echo "setup: installing ${missing_slurm[*]} (for the Slurm engine's test)"
  $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing_slurm[@]}" ||
    echo "setup: WARNING: could not install ${missing_slurm[*]}; the test SlurmCluster.* will fail" >&2
fi
echo "setup: done"
