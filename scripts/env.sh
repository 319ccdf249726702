# Sourced by the project's scripts: fetches MuJoCo, CoACD, three.js and Menagerie's 2F-85 if needed. The build finds MuJoCo
# through .cargo/config.toml and bakes its folder into the binaries' rpath; mjgrasp opens CoACD
# from third_party/coacd at run time. Nothing else is exported.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/fetch-mujoco.sh"
"$ROOT/scripts/fetch-coacd.sh"
"$ROOT/scripts/fetch-three.sh"
"$ROOT/scripts/fetch-menagerie.sh"
cd "$ROOT"
