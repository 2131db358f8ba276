#!/usr/bin/env python3
"""Writes scenes/prism-rainbow.pbrt: scenes/prism.pbrt (a white beam split into a rainbow
on a screen by a dense-flint prism) rendered by photon mapping instead of light tracing.

The geometry, lights, camera and film are prism.pbrt's, read from that file (written by
scenes/gen_prism.py: run that first if you change it); only the comments, the Sampler and
the Integrator change. The beam is 1.1 cm wide at the prism and its fan is about 10 cm
long on the screen, so the gather radius starts at 3 mm (SPPM shrinks it per pixel as
photons arrive): the colours stay sharp, and the spot light's photons, one wavelength
each, fill the rainbow in a few iterations. Unlike light tracing, SPPM also renders the
glass seen directly (the reflections on its faces, the pedestal seen through it).
Run: python3 scenes/gen_prism_rainbow.py
"""
import os

ITERS = 128
PHOTONS = 1000000
RADIUS = 0.003  # metres

here = os.path.dirname(os.path.abspath(__file__))
src = open(os.path.join(here, "prism.pbrt")).read().splitlines()
body = [l for l in src if not l.startswith("#")]
out = []
w = out.append
w("# A white beam split into a rainbow by a dense-flint prism (Schott N-SF11, pbrt-v4's")
w('# "glass-F11"), rendered by stochastic progressive photon mapping: scenes/prism.pbrt')
w("# (scenes/gen_prism.py's geometry, lights and camera) with Integrator \"sppm\", written by")
w("# scenes/gen_prism_rainbow.py. A narrow D65 spot light sends the beam into the prism at")
w("# minimum deviation; each wavelength leaves at its own angle and the fan lands on a white")
w("# screen as a rainbow (a caustic: light -> glass -> screen -> camera). Each photon carries")
w("# one wavelength and is refracted by the glass at it; %d iterations of %d photons each,"
  % (ITERS, PHOTONS))
w("# gathered within %g mm at first (the rainbow is about 1 cm wide), keep the colours"
  % (RADIUS * 1000))
w("# sharp. Unlike prism.pbrt's light tracer, SPPM also shows the glass itself: the")
w("# reflections on its faces and the pedestal seen through it (without the photons' light:")
w("# a camera path narrowed to one wavelength by the dispersive glass gathers none).")
w("# Render: prism render scenes/prism-rainbow.pbrt -o prism-rainbow.png (about a minute on")
w("#   2 cores).")
n_sampler = n_integrator = 0
for l in body:
    if l.startswith("Sampler "):
        l = 'Sampler "zsobol" "integer pixelsamples" %d  # SPPM: the iterations' % ITERS
        n_sampler += 1
    elif l.startswith("Integrator "):
        l = ('Integrator "sppm" "integer maxdepth" 6 "integer photonsperiteration" %d '
             '"float radius" %g' % (PHOTONS, RADIUS))
        n_integrator += 1
    l = l.replace('"string filename" "prism.png"', '"string filename" "prism-rainbow.png"')
    w(l)
assert n_sampler == 1 and n_integrator == 1, "prism.pbrt: expected one Sampler and one Integrator"
path = os.path.join(here, "prism-rainbow.pbrt")
open(path, "w").write("\n".join(out) + "\n")
print("wrote", path)
