#!/usr/bin/env python3
"""Writes the two prism scenes: scenes/prism.pbrt, a white beam split into a rainbow on a
screen (light tracing), and scenes/prism-view.pbrt, a white slit lamp seen through the same
dense-flint (SF11) prism (path tracing).

The prism is placed at minimum deviation for n_d, the z axis meeting the middle of its
entrance face. prism-view.pbrt: the camera looks along that axis, the slit stands D metres
beyond the exit face along the deviated ray of 587.6 nm, so each wavelength's image of the
slit lands at its own angle and the exit face shows the slit's spectrum as a rainbow.
prism.pbrt: a narrow spot light on that axis sends a white beam into the prism, and the
dispersed fan lands on a white screen beyond it, seen by a camera above the bench.
Run: python3 scenes/gen_prism.py
"""
import math
import os

# Schott N-SF11 Sellmeier coefficients (as in crates/prism/src/spectrum/dispersion.rs).
B = (1.73759695, 0.313747346, 1.89878101)
C = (0.013188707, 0.0623068142, 155.23629)


def sf11(lam_nm):
    l2 = (lam_nm / 1000.0) ** 2
    return math.sqrt(1 + sum(b * l2 / (l2 - c) for b, c in zip(B, C)))


A = math.radians(60.0)
N_D = sf11(587.56)
DEV = 2 * math.asin(N_D * math.sin(A / 2)) - A  # minimum deviation at n_d
S = 0.3  # side of the prism's triangle (m)
HGT = 0.3  # prism height (m)
ZP = 1.2  # distance from the camera to the entrance point
D = 2.5  # exit point to slit
SLIT_W = 0.035  # slit width (m): about 0.8 degrees from the exit face
SLIT_H = 2.0
BASE = 0.5  # the prism stands on a dark pedestal this high
OFF = math.radians(3.5)  # slit direction beyond the deviated ray, to centre the rainbow


def rot(p, a):
    c, s = math.cos(a), math.sin(a)
    return (c * p[0] - s * p[1], s * p[0] + c * p[1])


# Canonical triangle, apex up, in (u, v); the internal ray is horizontal at mid height.
h = S * math.sqrt(3) / 2
tri = [(-S / 2, 0.0), (S / 2, 0.0), (0.0, h)]
entry = (-S / 4, h / 2)
exit_ = (S / 4, h / 2)
# Rotate by -DEV/2 so the incoming ray (cos DEV/2, sin DEV/2) becomes +u, then map
# u -> z, v -> x and move the entry point onto the camera's axis at z = ZP.
e = rot(entry, -DEV / 2)


def world(p):
    q = rot(p, -DEV / 2)
    return (q[1] - e[1], q[0] - e[0] + ZP)  # (x, z)


verts2 = [world(p) for p in tri]
ex = world(exit_)
out = (-math.sin(DEV + OFF), math.cos(DEV + OFF))  # (x, z) towards the slit
slit = (ex[0] + D * out[0], ex[1] + D * out[1])
# The slit faces the prism: its lateral direction is perpendicular to `out`.
lat = (out[1], -out[0])

y0 = BASE + HGT / 2
cen = (sum(v[0] for v in verts2) / 3, sum(v[1] for v in verts2) / 3)
lines = []
w = lines.append
w("# A white slit lamp seen through a dense-flint prism (Schott N-SF11, pbrt-v4's")
w('# "glass-F11"), written by scenes/gen_prism.py. The prism stands at minimum deviation')
w("# (%.2f degrees at n_d = %.5f) for the camera's axis; the slit is %.1f m beyond its exit"
  % (math.degrees(DEV), N_D, D))
w("# face along the deviated ray, out of the frame. Each wavelength leaves the prism at its")
w("# own angle (%.1f degrees between 450 and 650 nm), so the exit face shows the slit as a"
  % math.degrees(
      (2 * math.asin(sf11(450) * 0.5) - A) - (2 * math.asin(sf11(650) * 0.5) - A)))
w("# rainbow over a dark floor, lit by a dim sky. The slit emits D65.")
w("# Render: prism render scenes/prism-view.pbrt -o docs/images/prism-view.png")
w('LookAt 0 %.4f 0  %.4f %.4f %.4f  0 1 0' % (y0 + 0.05, cen[0], y0 - 0.05, cen[1]))
w('Camera "perspective" "float fov" 24')
w('Film "rgb" "integer xresolution" 480 "integer yresolution" 320 "string filename" "prism-view.png"')
w('Sampler "zsobol" "integer pixelsamples" 1024')
w('Integrator "path" "integer maxdepth" 8')
w("WorldBegin")
w('LightSource "infinite" "rgb L" [ 0.05 0.06 0.08 ]')
w("AttributeBegin  # a dark checkered floor, seen bent through the glass")
w('  Texture "checks" "spectrum" "checkerboard" "float uscale" 24 "float vscale" 24')
w('    "rgb tex1" [ 0.25 0.25 0.25 ] "rgb tex2" [ 0.04 0.04 0.04 ]')
w('  Material "diffuse" "texture reflectance" "checks"')
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]')
w('    "point3 P" [ -3 0 -1  3 0 -1  3 0 5  -3 0 5 ] "point2 uv" [ 0 0  1 0  1 1  0 1 ]')
w("AttributeEnd")
P = []
for (x, z) in verts2:
    P.append((x, BASE, z))
for (x, z) in verts2:
    P.append((x, BASE + HGT, z))
# Two caps and three sides (outward winding does not matter for a dielectric).
idx = [0, 2, 1, 3, 4, 5, 0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4, 2, 0, 3, 2, 3, 5]
r, hb = 0.12, BASE / 2
box = [(-r, -hb, -r), (r, -hb, -r), (r, -hb, r), (-r, -hb, r), (-r, hb, -r), (r, hb, -r), (r, hb, r), (-r, hb, r)]


def prism_and_pedestal(w, pedestal_reflectance):
    """The F11 prism and the box it stands on."""
    w("AttributeBegin  # the prism")
    w('  Material "dielectric" "spectrum eta" "glass-F11"')
    w('  Shape "trianglemesh" "integer indices" [ %s ]' % " ".join(map(str, idx)))
    w('    "point3 P" [ %s ]' % "  ".join("%.5f %.5f %.5f" % p for p in P))
    w("AttributeEnd")
    w("AttributeBegin  # the pedestal")
    w('  Material "diffuse" "rgb reflectance" [ %g %g %g ]' % ((pedestal_reflectance,) * 3))
    w('  Translate %.4f %.4f %.4f' % (cen[0], BASE / 2, cen[1]))
    w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3  4 5 6 4 6 7  0 1 5 0 5 4  1 2 6 1 6 5  2 3 7 2 7 6  3 0 4 3 4 7 ]')
    w('    "point3 P" [ %s ]' % "  ".join("%g %g %g" % p for p in box))
    w("AttributeEnd")


prism_and_pedestal(w, 0.03)
w("AttributeBegin  # the slit, facing the prism")
w('  AreaLightSource "diffuse" "spectrum L" "stdillum-D65" "float scale" 40 "bool twosided" true')
c0 = (slit[0] - lat[0] * SLIT_W / 2, slit[1] - lat[1] * SLIT_W / 2)
c1 = (slit[0] + lat[0] * SLIT_W / 2, slit[1] + lat[1] * SLIT_W / 2)
ylo, yhi = y0 - SLIT_H / 2, y0 + SLIT_H / 2
Q = [(c0[0], ylo, c0[1]), (c1[0], ylo, c1[1]), (c1[0], yhi, c1[1]), (c0[0], yhi, c0[1])]
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]')
w('    "point3 P" [ %s ]' % "  ".join("%.5f %.5f %.5f" % p for p in Q))
w("AttributeEnd")
here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "prism-view.pbrt")
open(path, "w").write("\n".join(lines) + "\n")
print("wrote", path, "deviation %.3f deg" % math.degrees(DEV))

# The beam: a spot light on the z axis aimed at the entrance point, a screen facing the
# prism SCREEN_D beyond the exit point along the deviated ray, square to it.
SCREEN_D = 2.0
CONE = 0.35  # the beam's half-angle (degrees): 1.1 cm wide at the prism
dev_out = (-math.sin(DEV), math.cos(DEV))
sc = (ex[0] + SCREEN_D * dev_out[0], ex[1] + SCREEN_D * dev_out[1])
slat = (dev_out[1], -dev_out[0])  # across the screen, horizontal
SW, SH = 1.2, 0.7
mid = ((cen[0] + sc[0]) / 2, (cen[1] + sc[1]) / 2)
# Above the bench, on the prism's side of the screen, looking down at the middle of the fan.
cam = (mid[0] - 2.0 * slat[0] - 0.9 * dev_out[0], y0 + 1.3, mid[1] - 2.0 * slat[1] - 0.9 * dev_out[1])
look = (mid[0] - 0.05 * dev_out[0], y0 - 0.1, mid[1] - 0.05 * dev_out[1])
b = []
w = b.append
w("# A white beam split into a rainbow by a dense-flint prism (Schott N-SF11, pbrt-v4's")
w('# "glass-F11"), written by scenes/gen_prism.py. A narrow D65 spot light sends the beam')
w("# into the prism at minimum deviation (%.2f degrees at n_d = %.5f); each wavelength"
  % (math.degrees(DEV), N_D))
w("# leaves at its own angle and the fan lands on a white screen %.1f m beyond the exit"
  % SCREEN_D)
w("# face. This is a caustic (light -> glass -> screen -> camera): light tracing renders it,")
w("# a path tracer could not (nothing reaches a point light by chance). The glass, seen")
w("# directly, is black in a light tracer; a dim overhead panel lights the bench.")
w("# Render: prism render scenes/prism.pbrt -o docs/images/prism.png")
w('LookAt %.4f %.4f %.4f  %.4f %.4f %.4f  0 1 0' % (cam[0], cam[1], cam[2], look[0], look[1], look[2]))
w('Camera "perspective" "float fov" 42')
w('Film "rgb" "integer xresolution" 480 "integer yresolution" 320 "string filename" "prism.png"')
w('Sampler "zsobol" "integer pixelsamples" 256')
w('Integrator "lightpath" "integer maxdepth" 6')
w("WorldBegin")
w('LightSource "spot" "point3 from" [ 0 %.4f -0.6 ] "point3 to" [ 0 %.4f %.4f ]' % (y0, y0, ZP))
w('  "float coneangle" %g "float conedeltaangle" 0.05 "spectrum I" "stdillum-D65" "float scale" 20000' % CONE)
w("AttributeBegin  # a dim overhead panel")
w('  AreaLightSource "diffuse" "rgb L" [ 1.5 1.5 1.5 ]')
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]')
w('    "point3 P" [ -2 3 0  0 3 0  0 3 2.5  -2 3 2.5 ]')
w("AttributeEnd")
w("AttributeBegin  # the floor")
w('  Material "diffuse" "rgb reflectance" [ 0.3 0.3 0.3 ]')
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]')
w('    "point3 P" [ -4 0 -2  4 0 -2  4 0 5  -4 0 5 ]')
w("AttributeEnd")
prism_and_pedestal(w, 0.5)
w("AttributeBegin  # the screen, square to the deviated ray")
w('  Material "diffuse" "rgb reflectance" [ 0.8 0.8 0.8 ]')
s0 = (sc[0] - slat[0] * SW / 2, sc[1] - slat[1] * SW / 2)
s1 = (sc[0] + slat[0] * SW / 2, sc[1] + slat[1] * SW / 2)
Q = [(s0[0], y0 - SH / 2, s0[1]), (s1[0], y0 - SH / 2, s1[1]), (s1[0], y0 + SH / 2, s1[1]), (s0[0], y0 + SH / 2, s0[1])]
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]')
w('    "point3 P" [ %s ]' % "  ".join("%.5f %.5f %.5f" % p for p in Q))
w("AttributeEnd")
path = os.path.join(here, "prism.pbrt")
open(path, "w").write("\n".join(b) + "\n")
print("wrote", path)
