#!/usr/bin/env bash
# Fetches libmujoco.so 3.17.0 (the version mujoco-rs 7.0.0 binds) from the PyPI wheel into
# third_party/mujoco/lib, idempotently. The build reads it through .cargo/config.toml.
set -euo pipefail
version=3.17.0
root=$(cd "$(dirname "$0")/.." && pwd)
lib="$root/third_party/mujoco/lib"
if [ -f "$lib/libmujoco.so.$version" ] && [ -L "$lib/libmujoco.so" ]; then
  exit 0
fi
mkdir -p "$lib"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "fetching mujoco==$version from PyPI" >&2
python3 -m pip download --quiet --no-deps --only-binary=:all: "mujoco==$version" -d "$tmp"
wheel=$(ls "$tmp"/mujoco-"$version"-*.whl)
python3 - "$wheel" "$lib" "$version" <<'PY'
import sys, zipfile, shutil, os
wheel, lib, version = sys.argv[1:]
name = f"mujoco/libmujoco.so.{version}"
with zipfile.ZipFile(wheel) as z, z.open(name) as src, open(os.path.join(lib, f"libmujoco.so.{version}.part"), "wb") as dst:
    shutil.copyfileobj(src, dst)
os.replace(os.path.join(lib, f"libmujoco.so.{version}.part"), os.path.join(lib, f"libmujoco.so.{version}"))
PY
ln -sfn "libmujoco.so.$version" "$lib/libmujoco.so"
echo "libmujoco $version in $lib" >&2
