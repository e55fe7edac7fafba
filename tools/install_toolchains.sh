#!/usr/bin/env bash
# Installs, from Debian's packages, what `make firmware` and the Arduino build test need
# (avr-gcc, avr-libc, simavr and its library, the Arduino AVR core, arm-none-eabi-gcc with
# newlib, qemu-system-arm) and chromium, which the report tests use. Idempotent: installs
# only the packages that are missing; needs root (CI runs as root) or sudo.
set -euo pipefail
packages=(gcc-avr binutils-avr avr-libc simavr libsimavr-dev libelf-dev pkg-config arduino-core-avr
          gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm chromium)
missing=()
for package in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
    echo "install_toolchains: all present"
    exit 0
fi
echo "install_toolchains: installing ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null
