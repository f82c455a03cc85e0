#!/usr/bin/env bash
# Install the Debian packages uwbloc's builds and tests need, when they are missing:
# the Cortex-M4 cross compiler and its C library, CMake, QEMU for running core tests on the
# real instruction set, and Chromium for the dashboard's browser tests (Playwright drives the
# system's browser; nothing downloads one). Needs root (or sudo); does nothing when everything
# is there.
set -euo pipefail

need=()
command -v arm-none-eabi-gcc >/dev/null || need+=(gcc-arm-none-eabi)
[ -e /usr/lib/arm-none-eabi/newlib/libc.a ] || [ -e /usr/lib/arm-none-eabi/lib/libc.a ] || need+=(libnewlib-arm-none-eabi)
command -v cmake >/dev/null || need+=(cmake)
command -v gcc >/dev/null || need+=(gcc)
command -v make >/dev/null || need+=(make)
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
[ -x /usr/bin/chromium ] || need+=(chromium)

if [ ${#need[@]} -eq 0 ]; then
	echo "toolchain: all present"
	exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "toolchain: installing ${need[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
