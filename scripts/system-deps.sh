#!/usr/bin/env bash
# System packages the tests need beyond Rust and Python: libclang (rust-fmi's fmi-sys runs
# bindgen at build time) and libtbb12 (libcosimpy's libcosimc.so). Installs them with apt-get
# when run as root; otherwise says what to install.
set -euo pipefail
need=()
if ! ldconfig -p 2>/dev/null | grep -q 'libclang\(-[0-9.]*\)\?\.so'; then
  need+=(libclang-dev)
fi
if ! ldconfig -p 2>/dev/null | grep -q 'libtbb\.so\.12'; then
  need+=(libtbb12)
fi
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "installing ${need[*]} with apt-get" >&2
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
else
  echo "missing system packages: ${need[*]} (Debian: sudo apt-get install ${need[*]})" >&2
  exit 1
fi
