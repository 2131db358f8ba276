#!/usr/bin/env bash
# The participating-media benchmark: cornell-fog (homogeneous fog around the camera and
# the box, volpath, 8 bounces) with prism and Mitsuba 3 llvm_ad_spectral, both against the
# 4096-spp reference: samples/s and mean-luminance ratio. Arguments go to bench.py,
# e.g. bash bench/fog.sh --runs 3 --spp 64.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
exec bash "$HERE/run.sh" --scenes cornell-fog "$@"
