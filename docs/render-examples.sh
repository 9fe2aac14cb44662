#!/usr/bin/env bash
# Renders the README's example images into docs/images/ (after scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
wg=./build/apps/cli/worldgen
$wg render scenes/default.toml -o docs/images/default.png
$wg render scenes/procedural.toml -o docs/images/procedural.png --width 480 --height 270
$wg render scenes/cumulus_study.toml -o docs/images/cumulus_study.png --width 480 --height 270
