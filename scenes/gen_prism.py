#!/usr/bin/env python3
"""Writes scenes/prism.pbrt: a white slit lamp seen through a dense-flint (SF11) prism.

The prism is placed at minimum deviation for n_d, the camera's axis meeting the middle
of its entrance face; the slit stands D metres beyond the exit face along the deviated
ray of 587.6 nm, so each wavelength's image of the slit lands at its own angle and the
exit face shows the slit's spectrum as a rainbow. Run: python3 scenes/gen_prism.py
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
w("# Render: prism render scenes/prism.pbrt -o docs/images/prism.png")
w('LookAt 0 %.4f 0  %.4f %.4f %.4f  0 1 0' % (y0 + 0.05, cen[0], y0 - 0.05, cen[1]))
w('Camera "perspective" "float fov" 24')
w('Film "rgb" "integer xresolution" 480 "integer yresolution" 320 "string filename" "prism.png"')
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
w("AttributeBegin  # the prism")
w('  Material "dielectric" "spectrum eta" "glass-F11"')
P = []
for (x, z) in verts2:
    P.append((x, BASE, z))
for (x, z) in verts2:
    P.append((x, BASE + HGT, z))
# Two caps and three sides (outward winding does not matter for a dielectric).
idx = [0, 2, 1, 3, 4, 5, 0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4, 2, 0, 3, 2, 3, 5]
w('  Shape "trianglemesh" "integer indices" [ %s ]' % " ".join(map(str, idx)))
w('    "point3 P" [ %s ]' % "  ".join("%.5f %.5f %.5f" % p for p in P))
w("AttributeEnd")
w("AttributeBegin  # the pedestal")
w('  Material "diffuse" "rgb reflectance" [ 0.03 0.03 0.03 ]')
w('  Translate %.4f %.4f %.4f' % (cen[0], BASE / 2, cen[1]))
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3  4 5 6 4 6 7  0 1 5 0 5 4  1 2 6 1 6 5  2 3 7 2 7 6  3 0 4 3 4 7 ]')
r, hb = 0.12, BASE / 2
box = [(-r, -hb, -r), (r, -hb, -r), (r, -hb, r), (-r, -hb, r), (-r, hb, -r), (r, hb, -r), (r, hb, r), (-r, hb, r)]
w('    "point3 P" [ %s ]' % "  ".join("%g %g %g" % p for p in box))
w("AttributeEnd")
w("AttributeBegin  # the slit, facing the prism")
w('  AreaLightSource "diffuse" "spectrum L" "stdillum-D65" "float scale" 40 "bool twosided" true')
c0 = (slit[0] - lat[0] * SLIT_W / 2, slit[1] - lat[1] * SLIT_W / 2)
c1 = (slit[0] + lat[0] * SLIT_W / 2, slit[1] + lat[1] * SLIT_W / 2)
ylo, yhi = y0 - SLIT_H / 2, y0 + SLIT_H / 2
Q = [(c0[0], ylo, c0[1]), (c1[0], ylo, c1[1]), (c1[0], yhi, c1[1]), (c0[0], yhi, c0[1])]
w('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]')
w('    "point3 P" [ %s ]' % "  ".join("%.5f %.5f %.5f" % p for p in Q))
w("AttributeEnd")
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "prism.pbrt")
open(path, "w").write("\n".join(lines) + "\n")
print("wrote", path, "deviation %.3f deg" % math.degrees(DEV))
