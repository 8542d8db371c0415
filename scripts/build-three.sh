#!/usr/bin/env bash
# Rebuild src/strongarm/display/assets/three.bundle.js: three.js with the GLTFLoader and
# OrbitControls add-ons, only the names assets/view3d.js uses (THREE.X), bundled by
# esbuild into one minified classic script defining the global THREE, so that the 3-D
# view can be inlined in a page whose Content-Security-Policy loads nothing.
# Needs node and npm (the npm registry, once); works in a temporary directory.
# Run it again whenever view3d.js starts using another THREE name.
set -euo pipefail

THREE_VERSION=${THREE_VERSION:-0.187.0}
ESBUILD_VERSION=${ESBUILD_VERSION:-0.28.2}
HERE=$(cd "$(dirname "$0")/.." && pwd)
ASSETS="$HERE/src/strongarm/display/assets"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

cd "$WORK"
npm init -y >/dev/null
npm install --no-audit --no-fund --silent "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION"

ADDONS="GLTFLoader OrbitControls"
NAMES=$(grep -o 'THREE\.[A-Za-z0-9_]*' "$ASSETS/view3d.js" | cut -d. -f2 | sort -u)
CORE=$(for n in $NAMES; do case " $ADDONS " in *" $n "*) ;; *) printf '%s, ' "$n";; esac; done)
{
    echo "export { ${CORE%, } } from 'three';"
    echo "export { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';"
    echo "export { OrbitControls } from 'three/addons/controls/OrbitControls.js';"
} > entry.js
cat entry.js

# the banner carries three.js's MIT licence itself, so every copy of the code (the
# installed package, each page written) keeps it
BANNER="/*! three.js r${THREE_VERSION#0.} with its GLTFLoader and OrbitControls add-ons; only
the names view3d.js uses, bundled by scripts/build-three.sh (esbuild ${ESBUILD_VERSION}).

$(cat node_modules/three/LICENSE)
*/"
node_modules/.bin/esbuild entry.js --bundle --minify --format=iife --global-name=THREE \
    --target=es2020 --legal-comments=none --banner:js="$BANNER" --outfile=three.bundle.js
if grep -qi '</script\|<!--' three.bundle.js; then
    echo "build-three: the bundle cannot be inlined in a <script> element" >&2
    exit 1
fi
cp three.bundle.js "$ASSETS/three.bundle.js"
cp node_modules/three/LICENSE "$ASSETS/three-LICENSE.txt"
ls -l "$ASSETS/three.bundle.js" "$ASSETS/three-LICENSE.txt"
