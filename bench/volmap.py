#!/usr/bin/env python3
"""volmap against volpath limited to single scattering, error against time.

usage: /work/.pyvenv/bin/python bench/volmap.py [--threads 2] [--ref-spp 16384]
           [--workdir DIR] [--no-build]

(python3 with numpy and OpenEXR; the helpers are bench/photon.py's.) The scene is the
tests' smoke plume under a spot light (tests/common's `smoke_plume`, tests/volmap.rs):
a 2x3x2 density grid with chromatic scattering over a floor, 40x32 pixels, written into
--workdir. The reference is volpath with "integer maxdepth" 1 (single scattering, what
volmap computes) at --ref-spp samples, seed 1000. Then volmap (default resolution and
step) and volpath (maxdepth 1) at a ladder of sample counts, seed 0, each timed by
prism's own summary: relMSE against the reference (photon.py's: mean over pixels and
channels of (a - b)^2 / (b^2 + 0.01)) and relMSE x seconds, the equal-time error
(lower is better; it assumes error falling as 1/t, which volmap's grid bias breaks once
the noise is below it). volmap's seconds include building its map.
"""
import argparse
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import photon  # noqa: E402

SCENE = r'''LookAt 0.2 1.1 4.6  0 0.8 0  0 1 0
Camera "perspective" "float fov" 38
Film "rgb" "integer xresolution" 40 "integer yresolution" 32
Sampler "independent" "integer pixelsamples" 16
Integrator {integrator}
WorldBegin
LightSource "spot" "point3 from" [-2 3 1] "point3 to" [0 0.6 0] "float coneangle" 25 "float conedeltaangle" 5 "blackbody I" [4500] "float scale" 30
Material "diffuse" "rgb reflectance" [ 0.55 0.55 0.52 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -8 0 -8  -8 0 8  8 0 8  8 0 -8 ]
MakeNamedMedium "smoke" "string type" "uniformgrid" "integer nx" 2 "integer ny" 3 "integer nz" 2
  "point3 p0" [ -0.5 0 -0.5 ] "point3 p1" [ 0.5 1.8 0.5 ]
  "float density" [ 0.2 1 1 0.3  2 0.5 0.8 1.5  1 1 0.1 0.7 ]
  "rgb sigma_a" [ 0.5 0.5 0.5 ] "rgb sigma_s" [ 3 2.5 2 ] "float g" 0.3
AttributeBegin
  MediumInterface "smoke" ""
  Material "interface"
  Translate 0 0.9 0
  Scale 0.5 0.9 0.5
  Shape "trianglemesh" "integer indices" [ 0 2 1 0 3 2  4 5 6 4 6 7  0 1 5 0 5 4  2 3 7 2 7 6  1 2 6 1 6 5  0 4 7 0 7 3 ]
    "point3 P" [ -1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1  -1 -1 1  1 -1 1  1 1 1  -1 1 1 ]
AttributeEnd
'''


def run(a, integrator, spp, seed, out):
    path = os.path.join(a.workdir, f'volmap-{integrator}.pbrt')
    with open(path, 'w') as f:
        f.write(SCENE.replace('{integrator}', f'"{integrator}" "integer maxdepth" 1'))
    cmd = [photon.PRISM, 'render', path, '-o', out, '--spp', str(spp), '--threads',
           str(a.threads), '--seed', str(seed)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode:
        sys.exit(p.stderr)
    m = photon.SUMMARY.search(p.stdout + p.stderr)
    return float(m.group(6))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--ref-spp', type=int, default=16384)
    p.add_argument('--workdir', default='/tmp/prism-volmap-bench')
    p.add_argument('--no-build', action='store_true')
    a = p.parse_args()
    os.makedirs(a.workdir, exist_ok=True)
    if not a.no_build:
        subprocess.run(['cargo', 'build', '--release', '-q'], cwd=photon.REPO, check=True)
    ref = os.path.join(a.workdir, 'reference.exr')
    secs = run(a, 'volpath', a.ref_spp, 1000, ref)
    print(f'reference: volpath maxdepth 1, {a.ref_spp} spp, {secs:.1f} s\n')
    print('| integrator | spp | seconds | relMSE | relMSE x s |')
    print('|---|---|---|---|---|')
    for integ, ladder in (('volmap', (4, 16, 64, 256)), ('volpath', (16, 64, 256, 1024))):
        for spp in ladder:
            out = os.path.join(a.workdir, f'{integ}-{spp}.exr')
            s = run(a, integ, spp, 0, out)
            e = photon.compare(out, ref)['relmse']
            print(f'| {integ} | {spp} | {s:.3f} | {e:.3e} | {e * s:.2e} |')


if __name__ == '__main__':
    main()
