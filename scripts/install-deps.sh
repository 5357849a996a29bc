#!/usr/bin/env bash
# Installs every Debian 12 package cbtrl needs. Idempotent; silent when all is present.
# Usage: bash scripts/install-deps.sh [fuzz|cluster|tidy]   (fuzz: Clang and libFuzzer, for scripts/fuzz.sh;
#        cluster: podman and debootstrap, for scripts/test-cluster.sh; tidy: clang-tidy-14, for scripts/tidy.sh)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libbox2d-dev libbullet-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libtinyxml2-dev libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libpng-dev
  libopenblas-pthread-dev      # the sanitized test build's matrix products (cmake/CbtrlOptions.cmake)
  libcpp-httplib-dev           # the live view's HTTP server (cbtrl view, --serve)
  chromium                     # the live view's page test (headless); skipped with a message without it
  openssl                      # scripts/make-certs.sh (DDS Security)
  clang-format-14              # scripts/format.sh; scripts/test.sh checks the tree is formatted
)
case "${1:-}" in
  fuzz) packages+=(clang libclang-rt-14-dev) ;;  # libFuzzer and the sanitizers' runtimes
  cluster) packages+=(podman runc catatonit debootstrap uidmap python3) ;;  # scripts/test-cluster.sh (toolchain.md, "Containers")
  tidy) packages+=(clang-tidy-14) ;;  # scripts/tidy.sh
  "") ;;
  *) echo "install-deps: unknown extra '$1' (fuzz, cluster or tidy)" >&2; exit 2 ;;
esac

missing=()
for p in "${packages[@]}"; do
  # dpkg-query prints "install ok installed" only for a fully installed package.
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
[[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
