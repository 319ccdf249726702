#!/usr/bin/env bash
# Fetches three.js 0.182.0 from its npm package into third_party/three, idempotently: the ES
# modules the HTML report's replay viewer uses, which the build inlines into every report page
# (build.rs). The registry's sha512 is checked. Two relative imports are turned into the bare
# specifiers of the page's import map, because a module inlined as a data: URL has no folder to
# resolve "./x.js" against; the script fails if an expected import is not found.
set -euo pipefail
version=0.182.0
integrity=GbHabT+Irv+ihI1/f5kIIsZ+Ef9Sl5A1Y7imvS5RQjWgtTPfPnZ43JmlYI7NtCRDK9zir20lQpfg8/9Yd02OvQ==
root=$(cd "$(dirname "$0")/.." && pwd)
dest="$root/third_party/three"
if [ -f "$dest/VERSION" ] && [ "$(cat "$dest/VERSION")" = "$version" ]; then
  exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "fetching three@$version from the npm registry" >&2
curl -fsSL --retry 3 -o "$tmp/three.tgz" "https://registry.npmjs.org/three/-/three-$version.tgz"
got=$(openssl dgst -sha512 -binary "$tmp/three.tgz" | base64 -w0)
if [ "$got" != "$integrity" ]; then
  echo "three-$version.tgz: sha512 $got is not the registry's $integrity" >&2
  exit 1
fi
tar xzf "$tmp/three.tgz" -C "$tmp" package/LICENSE package/build/three.core.min.js package/build/three.module.min.js \
  package/examples/jsm/loaders/GLTFLoader.js package/examples/jsm/utils/BufferGeometryUtils.js package/examples/jsm/controls/OrbitControls.js
rm -rf "$dest.part"
mkdir -p "$dest.part"
python3 - "$tmp/package" "$dest.part" <<'PY'
import pathlib, sys
src, out = map(pathlib.Path, sys.argv[1:])
# file in the package -> (file written, [(import as published, bare specifier)])
modules = {
    "build/three.core.min.js": ("three.core.min.js", []),
    "build/three.module.min.js": ("three.module.min.js", [('from"./three.core.min.js"', 'from"three/core"')]),
    "examples/jsm/loaders/GLTFLoader.js": ("GLTFLoader.js", [("from '../utils/BufferGeometryUtils.js'", "from 'three/addons/utils/BufferGeometryUtils.js'")]),
    "examples/jsm/utils/BufferGeometryUtils.js": ("BufferGeometryUtils.js", []),
    "examples/jsm/controls/OrbitControls.js": ("OrbitControls.js", []),
}
for name, (written, rewrites) in modules.items():
    text = (src / name).read_text()
    for old, new in rewrites:
        if old not in text:
            sys.exit(f"three.js {name}: import {old} not found")
        text = text.replace(old, new)
    for relative in ("from\"./", "from './", "from \"../", "from '../"):
        if relative in text:
            sys.exit(f"three.js {name}: a relative import is left ({relative}…)")
    (out / written).write_text(text)
(out / "LICENSE").write_text((src / "LICENSE").read_text())
PY
echo "$version" > "$dest.part/VERSION"
rm -rf "$dest"
mv "$dest.part" "$dest"
echo "three.js $version in $dest" >&2
