#!/bin/bash
# Install Debian packages only when something is missing; explain clearly when we cannot.
set -uo pipefail
missing=()
for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
    SUDO=sudo
    command -v sudo >/dev/null || { echo "apt-install: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
else
    SUDO=
fi
echo "apt-install: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >/tmp/apt-install.log 2>&1; then
    echo "apt-install: could not install ${missing[*]} (see /tmp/apt-install.log):" >&2
    tail -5 /tmp/apt-install.log >&2
    exit 1
fi
