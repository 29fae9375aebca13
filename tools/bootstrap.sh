#!/usr/bin/env bash
# bootstrap.sh — install what a fresh Debian/Ubuntu machine lacks for aerohook:
# the Cortex-M7 cross toolchain with newlib, qemu for the target tests, a C/C++
# host compiler, PJRC's teensy_loader_cli and chromium (the report-page test). Python packages are installed into .venv by `make setup`.
# Safe to run again: it installs only what is missing.
set -euo pipefail

need=()
command -v arm-none-eabi-gcc >/dev/null 2>&1 || need+=(gcc-arm-none-eabi)
[ -d /usr/lib/arm-none-eabi/newlib ] || [ -f /usr/lib/arm-none-eabi/lib/libc.a ] || need+=(libnewlib-arm-none-eabi)
[ -f /usr/lib/arm-none-eabi/lib/thumb/v7e-m+dp/hard/libstdc++.a ] || need+=(libstdc++-arm-none-eabi-newlib)
command -v qemu-system-arm >/dev/null 2>&1 || need+=(qemu-system-arm)
command -v g++ >/dev/null 2>&1 || need+=(g++)
command -v make >/dev/null 2>&1 || need+=(make)
# PJRC's loader for `aerohook flash` (the board is flashed over USB, no IDE needed)
command -v teensy_loader_cli >/dev/null 2>&1 || need+=(teensy-loader-cli)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need+=(python3-venv)
# a real browser for the flight-report page test (headless)
command -v chromium >/dev/null 2>&1 || need+=(chromium)

if [ ${#need[@]} -eq 0 ]; then
    echo "bootstrap: system packages present"
    exit 0
fi
echo "bootstrap: installing ${need[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
