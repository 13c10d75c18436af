#!/usr/bin/env bash
# Installs every Debian 12 package powderflow needs. Idempotent and quiet:
# packages already present are skipped, apt-get runs only when one is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libhdf5-dev hdf5-tools zlib1g-dev
  libeigen3-dev libboost-program-options-dev
  libvtk9-dev xvfb xauth
  libgtest-dev python3
)
# The peer engine (without its recommended paraview, which conflicts with libvtk9-dev)
# and the browser the report test opens the sweep report in.
peer_packages=(liggghts openmpi-bin chromium)

missing() {
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || echo "$p"
  done
}

need=$(missing "${packages[@]}")
need_peer=$(missing "${peer_packages[@]}")
if [ -z "$need" ] && [ -z "$need_peer" ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "setup.sh: missing packages: $need $need_peer; run as root (or with sudo)" >&2
  exit 1
fi
echo "setup.sh: installing $need $need_peer" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
if [ -n "$need" ]; then
  # shellcheck disable=SC2086
  apt-get install -y -qq $need >/dev/null
fi
if [ -n "$need_peer" ]; then
  # shellcheck disable=SC2086
  apt-get install -y -qq --no-install-recommends $need_peer >/dev/null
fi
