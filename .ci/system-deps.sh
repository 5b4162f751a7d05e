#!/usr/bin/env bash
# The Debian packages the window's tests need (Xvfb and the X/GL libraries Qt and VTK load;
# see shared/STACK.md, "The window"), and the X libraries Blender's Python module (bpy, the
# [blender] extra) links to even headless (found with ldd on its modules: libX11, Xext,
# Xfixes, Xi, Xrender, Xt, SM, ICE, xkbcommon, GL). Does nothing when they are all installed;
# otherwise, as root, runs apt-get update once and installs them. Without root or apt-get it
# says what is missing and leaves it: the GUI tests then skip with that reason, the rest of the
# suite runs.
set -euo pipefail
PACKAGES=(
    xvfb xauth libxcb-icccm4 libxcb-keysyms1 libxcb-cursor0 libxkbcommon-x11-0 libxcb-image0
    libxcb-randr0 libxcb-render-util0 libxcb-shape0 libxcb-xkb1 libx11-xcb1 libegl1
    libegl-mesa0 libgl1 libgl1-mesa-dri libglx-mesa0 libfontconfig1 libdbus-1-3
    libx11-6 libxext6 libxfixes3 libxi6 libxrender1 libxt6 libsm6 libice6 libxkbcommon0
)
command -v dpkg-query >/dev/null 2>&1 || exit 0  # not Debian: nothing this script can do
missing=()
for p in "${PACKAGES[@]}"; do
    status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
    [ "$status" = installed ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "system-deps: not root, so not installing: ${missing[*]} (the GUI tests will skip)" >&2
    exit 0
fi
echo "system-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${PACKAGES[@]}" >/dev/null
