#!/usr/bin/env bash
# The Python package as a manylinux wheel and an sdist, into target/wheels/ (version: Cargo.toml's).
# The extension is linked with zig against glibc 2.28 (maturin --zig), stripped, and checked with
# auditwheel (`show`, then `repair` to the manylinux_2_28 tag) and `twine check`. libmujoco is not
# bundled: the wheel depends on mujoco==3.17.0 and loads that wheel's libmujoco.so.3.17.0 at
# import (one copy in a process that also imports mujoco); CoACD likewise comes from coacd==1.0.14.
# Prints the wheel's path last. Tools go into target/wheel-tools (a venv), fetched once from PyPI.
set -euo pipefail
source "$(dirname "$0")/env.sh"
tools=target/wheel-tools
if [ ! -x "$tools/bin/maturin" ]; then
  python3 -m venv "$tools"
  "$tools/bin/python" -m pip install --quiet --upgrade pip
  "$tools/bin/python" -m pip install --quiet "maturin>=1.7,<2" "ziglang==0.13.*" "auditwheel>=6" patchelf twine
fi
export PATH="$PWD/$tools/bin:$PATH"
# The workspace's one version (Cargo.toml [workspace.package]); maturin gives it to the wheel.
version=$(sed -n '/^\[workspace.package\]/,/^\[/s/^version = "\(.*\)"/\1/p' Cargo.toml)
raw=target/wheels/raw
rm -rf "$raw" && mkdir -p "$raw"
maturin build --quiet --release --strip --zig --compatibility manylinux_2_28 --auditwheel skip \
  --manifest-path python/Cargo.toml --interpreter python3 --out "$raw" >&2
wheel=$(ls "$raw"/mjgrasp-"$version"-*.whl)
auditwheel show "$wheel" >&2
auditwheel repair --exclude libmujoco.so.3.17.0 --plat manylinux_2_28_x86_64 -w target/wheels "$wheel" >&2
maturin sdist --manifest-path python/Cargo.toml --out target/wheels >&2
repaired=$(ls target/wheels/mjgrasp-"$version"-*manylinux_2_28_x86_64*.whl)
twine check --strict "$repaired" target/wheels/mjgrasp-"$version".tar.gz >&2
echo "$repaired"
