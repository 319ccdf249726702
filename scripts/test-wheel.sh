#!/usr/bin/env bash
# The wheel where the repository is absent: installs WHEEL (default: scripts/build-wheel.sh's) into
# a fresh venv in a scratch folder outside the checkout and runs python/wheel-tests there, with no
# Rust toolchain on PATH and nothing of the repository's environment. Prints the install's time.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
wheel=$(realpath "${1:-$("$root/scripts/build-wheel.sh" | tail -1)}")
scratch=$(mktemp -d "${TMPDIR:-/tmp}/mjgrasp-wheel.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
cp "$root/python/wheel-tests/test_wheel.py" "$scratch/"
python=$(command -v python3)
"$python" -m venv "$scratch/venv"
clean_env=(env -i HOME="$HOME" TMPDIR="${TMPDIR:-/tmp}" PATH="$scratch/venv/bin:/usr/bin:/bin" LANG=C.UTF-8)
started=$(date +%s%N)
(cd "$scratch" && "${clean_env[@]}" python -m pip install --quiet --upgrade pip && "${clean_env[@]}" python -m pip install --quiet "$wheel" pytest)
elapsed_ms=$(( ($(date +%s%N) - started) / 1000000 ))
echo "wheel installed in a fresh venv in $((elapsed_ms / 1000)).$(printf %03d $((elapsed_ms % 1000))) s: $(basename "$wheel")"
cd "$scratch" && "${clean_env[@]}" python -m pytest -q -p no:cacheprovider test_wheel.py
