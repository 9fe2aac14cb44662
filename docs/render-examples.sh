#!/usr/bin/env bash
# Renders the README's example images into docs/images/ (after scripts/build.sh): each scene
# by raycast (the paper's single scattering) and by volpath (multiple scattering), and prints
# the line each render ends with (size, samples, time) for the captions.
set -euo pipefail
cd "$(dirname "$0")/.."
wg=./build/apps/cli/worldgen
render() { "$wg" render "$@" 2>/dev/null | tail -1; }
render scenes/default.toml -o docs/images/default.png --spp 4
render scenes/default.toml -o docs/images/default_volpath.png --integrator volpath --width 480 --height 270 --spp 256
render scenes/valley_sunset.toml -o docs/images/valley_sunset.png --width 480 --height 270 --spp 4
render scenes/valley_sunset.toml -o docs/images/valley_sunset_volpath.png --integrator volpath --width 480 --height 270 --spp 256
render scenes/cumulus_study.toml -o docs/images/cumulus_study.png --width 480 --height 270 --spp 4
render scenes/cumulus_study.toml -o docs/images/cumulus_study_volpath.png --integrator volpath --width 480 --height 270 --spp 512
render scenes/procedural.toml -o docs/images/procedural.png --width 480 --height 270 --spp 4
render scenes/procedural.toml -o docs/images/procedural_volpath.png --integrator volpath --width 480 --height 270 --spp 256
