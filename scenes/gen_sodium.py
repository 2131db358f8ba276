#!/usr/bin/env python3
"""Writes scenes/sodium.pbrt: the same objects under two lamps of the same colour.

Left booth: low-pressure sodium ("prism-lps", the Na D doublet at 589 nm). Right booth:
prism's red+green lamp ("prism-red-green", narrow lines at 555 and 620 nm in the ratio
that gives sodium's sRGB colour). A wall keeps each lamp's light in its booth. The five
spheres in each booth have the band reflectances of tests/metamer.rs: grey 0.5, blue
(400-500 nm), green (520-560 nm), amber (580-600 nm) and red (610-700 nm).
Run: python3 scenes/gen_sodium.py
"""
import os

BANDS = [
    ("grey", "360 0.5 830 0.5"),
    ("blue", "360 0 399 0 400 0.8 500 0.8 501 0 830 0"),
    ("green", "360 0 519 0 520 0.8 560 0.8 561 0 830 0"),
    ("amber", "360 0 579 0 580 0.8 600 0.8 601 0 830 0"),
    ("red", "360 0 609 0 610 0.8 700 0.8 701 0 830 0"),
]
L = []
w = L.append
w("# Same colour, different spectra (written by scenes/gen_sodium.py). Left: a low-pressure")
w('# sodium lamp ("prism-lps"); right: a red+green lamp ("prism-red-green", 555 + 620 nm)')
w("# of the same sRGB colour and luminance. The spheres are, left to right in each booth,")
w("# grey, blue (400-500 nm), green (520-560 nm), amber (580-600 nm) and red (610-700 nm):")
w("# grey looks the same under both lamps, green and red are black under sodium, amber is")
w("# black under red+green, blue is black under both.")
w("# Render: prism render scenes/sodium.pbrt -o docs/images/sodium.png")
w("LookAt 0 0.95 -2.4  0 0.3 1.2  0 1 0")
w('Camera "perspective" "float fov" 32')
w('Film "rgb" "integer xresolution" 640 "integer yresolution" 300 "string filename" "sodium.png"')
w('Sampler "zsobol" "integer pixelsamples" 512')
w('Integrator "path" "integer maxdepth" 4')
w("WorldBegin")
for name, pairs in BANDS:
    w('MakeNamedMaterial "%s" "string type" "diffuse" "spectrum reflectance" [ %s ]' % (name, pairs))
w('NamedMaterial "grey"')
w("# floor, back wall and the wall between the booths")
w('Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -3 0 -3  3 0 -3  3 0 3  -3 0 3 ]')
w('Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -3 0 3  3 0 3  3 3 3  -3 3 3 ]')
w('Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3  4 5 6 4 6 7  0 3 7 0 7 4 ]')
w('    "point3 P" [ -0.02 0 0.2  -0.02 0 3  -0.02 3 3  -0.02 3 0.2  0.02 0 0.2  0.02 0 3  0.02 3 3  0.02 3 0.2 ]')
for side, lamp in ((-1, "prism-lps"), (1, "prism-red-green")):
    cx = 1.1 * side
    w("AttributeBegin  # %s booth" % lamp)
    w('  AreaLightSource "diffuse" "spectrum L" "%s" "float scale" 6 "bool twosided" true' % lamp)
    w('  Material "diffuse" "spectrum reflectance" [ 360 0 830 0 ]')
    # A downward-facing panel over the spheres (indices ordered for a -y normal).
    x0, x1, z0, z1, y = cx - 0.6, cx + 0.6, 0.6, 1.8, 1.6
    w('  Shape "trianglemesh" "integer indices" [ 0 2 1 0 3 2 ] "point3 P" [ %g %g %g  %g %g %g  %g %g %g  %g %g %g ]'
      % (x0, y, z0, x1, y, z0, x1, y, z1, x0, y, z1))
    w("AttributeEnd")
    for i, (name, _) in enumerate(BANDS):
        x = cx + (i - 2) * 0.36
        w('AttributeBegin NamedMaterial "%s" Translate %.3f 0.15 1.2 Shape "sphere" "float radius" 0.15 AttributeEnd'
          % (name, x))
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sodium.pbrt")
open(path, "w").write("\n".join(L) + "\n")
print("wrote", path)
