#!/bin/sh
# Runs scripts/paraview_check.py with Debian's ParaView 5.11 without installing it (its
# python3-paraview conflicts with libvtk9-dev): the two .debs are downloaded with apt-get and
# unpacked into a scratch directory, which is removed afterwards.
#   scripts/paraview_check.sh RUN.xmf DIR/particles.pvd
set -eu
[ $# -eq 2 ] || { echo "usage: $0 RUN.xmf DIR/particles.pvd" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
xmf=$(realpath "$1")
pvd=$(realpath "$2")
scratch=$(mktemp -d)
chown _apt "$scratch" 2>/dev/null || true  # apt-get downloads as user _apt
trap 'rm -rf "$scratch"' EXIT
cd "$scratch"
apt-get download paraview python3-paraview >/dev/null
for deb in ./*.deb; do dpkg -x "$deb" root; done
LD_LIBRARY_PATH="$scratch/root/usr/lib/x86_64-linux-gnu" \
PYTHONPATH="$scratch/root/usr/lib/python3/dist-packages" \
  "$scratch/root/usr/bin/pvpython" "$here/paraview_check.py" "$xmf" "$pvd"
