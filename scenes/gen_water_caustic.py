#!/usr/bin/env python3
"""Writes scenes/water-caustic.pbrt: light through a wavy water surface onto the floor of
a pool, after Bitterli's "water-caustic" test scene.

A 2 x 2 m pool, its floor tiled, is filled to WATER_Y with water; the water is only its
surface: a heightfield of a few summed sine waves (a GRID x GRID grid of quads, two
triangles each, with the waves' exact normals as per-vertex "normal N" so that the
refraction is smooth), a dielectric of eta 1.33 (the volume below it is vacuum, so there
is no absorption). A small, bright square light high above the pool shines through it:
each wave crest is a weak lens that focuses the light a little above or below the floor,
and together they draw the bright, sharp network of a pool's caustics on the floor and the
walls. The camera looks down through the surface at an angle, so what it sees of the floor
is a light -> water -> floor -> water -> camera path: photon mapping renders it, a path
tracer only when a bounce from the floor happens to refract through the waves onto the
light, a light tracer never (the camera cannot be reached through the water). The light's
glints in the waves (camera -> water -> light, a reflection sampled with probability F and
weight 1, so a sample of the light's full radiance) are rare, bright samples for every
integrator here: a few per 64 iterations at 320x240.
Run: python3 scenes/gen_water_caustic.py
"""
import math
import os

HALF = 1.0  # the pool: x, z in [-HALF, HALF], floor at y = 0
RIM = 1.0  # the top of its walls, and the deck around it
WATER_Y = 0.7
GRID = 60  # quads per side of the water surface: 2 GRID^2 triangles
# Waves: (amplitude m, wavelength m, direction degrees, phase). Their curvature
# a (2 pi / wavelength)^2, summed, is a few per metre, so the crests focus the light at
# about the water's depth (a surface of curvature c focuses at n / ((n - 1) c)).
WAVES = [(0.0120, 0.62, 10.0, 0.0), (0.0090, 0.47, 67.0, 1.3), (0.0075, 0.37, 128.0, 2.1),
         (0.0055, 0.29, 191.0, 4.0), (0.0045, 0.23, 253.0, 0.7), (0.0030, 0.17, 317.0, 5.2),
         (0.0020, 0.13, 35.0, 3.3)]
ETA = 1.33
LIGHT = (0.35, 2.4, -0.45)  # centre of the light, facing down
LIGHT_HALF = 0.05
LIGHT_L = 1920.0  # about 60 W from a 10 cm square
RES = (320, 240)
RADIUS = 0.01  # initial gather radius: 0.5 % of the pool
PHOTONS = 500000
ITERS = 160


def height(x, z):
    h, dx, dz = WATER_Y, 0.0, 0.0
    for a, lam, deg, ph in WAVES:
        k = 2 * math.pi / lam
        ux, uz = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        s = k * (ux * x + uz * z) + ph
        h += a * math.sin(s)
        dx += a * k * ux * math.cos(s)
        dz += a * k * uz * math.cos(s)
    return h, dx, dz


def quad(pts, uv=None):
    s = ('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]\n'
         '    "point3 P" [ %s ]' % "  ".join("%g %g %g" % p for p in pts))
    if uv:
        s += '\n    "point2 uv" [ %s ]' % "  ".join("%g %g" % t for t in uv)
    return s


curv = sum(a * (2 * math.pi / lam) ** 2 for a, lam, _, _ in WAVES)
L = []
w = L.append
w("# Light through a wavy water surface onto a pool floor (caustics), written by")
w("# scenes/gen_water_caustic.py after Bitterli's \"water-caustic\" scene. A 2 x 2 m pool,")
w("# filled to %g m, its floor tiled; the water is only its surface, a heightfield of %d"
  % (WATER_Y, len(WAVES)))
w("# summed sine waves (wavelengths %g-%g m, %d triangles with per-vertex normals), a"
  % (min(v[1] for v in WAVES), max(v[1] for v in WAVES), 2 * GRID * GRID))
w("# dielectric of eta %g (vacuum below it). A %g cm square light %g m above the floor shines"
  % (ETA, 200 * LIGHT_HALF, LIGHT[1]))
w("# through it; the crests (summed curvature up to %.1f per m) focus it into a bright"
  % curv)
w("# network of caustics on the floor and the walls, which the camera sees through the")
w("# water: light -> water -> floor -> water -> camera, which photon mapping renders, a path")
w("# tracer only by chance and a light tracer not at all. The light's reflections in the")
w("# waves (glints) are found by camera paths alone, every integrator's rare, bright samples.")
w("# Render: prism render scenes/water-caustic.pbrt -o water-caustic.png")
w("#   (SPPM: %d iterations of %d photons, about a minute on 2 cores)." % (ITERS, PHOTONS))
w("LookAt 0 2.7 1.4  0 0.0 -0.35  0 1 0")
w('Camera "perspective" "float fov" 45')
w('Film "rgb" "integer xresolution" %d "integer yresolution" %d' % RES)
w('  "string filename" "water-caustic.exr"')
w('PixelFilter "gaussian" "float sigma" 0.5 "float xradius" 1.5 "float yradius" 1.5')
w('Sampler "independent" "integer pixelsamples" %d  # SPPM: the iterations' % ITERS)
w('Integrator "sppm" "integer maxdepth" 8 "integer photonsperiteration" %d "float radius" %g'
  % (PHOTONS, RADIUS))
w("WorldBegin")
w("AttributeBegin  # the light, facing down")
w('  AreaLightSource "diffuse" "blackbody L" 5800 "float scale" %g' % LIGHT_L)
w('  Material "diffuse" "rgb reflectance" [ 0 0 0 ]')
cx, cy, cz = LIGHT
h = LIGHT_HALF
# Wound so that its normal (pbrt: (p0 - p2) x (p1 - p2)) points down, the side it lights.
w(quad([(cx - h, cy, cz - h), (cx + h, cy, cz - h), (cx + h, cy, cz + h), (cx - h, cy, cz + h)]))
w("AttributeEnd")
b = HALF
w("AttributeBegin  # the pool floor: 10 x 10 tiles")
w('  Texture "tiles" "spectrum" "checkerboard" "float uscale" 10 "float vscale" 10')
w('    "rgb tex1" [ 0.62 0.74 0.78 ] "rgb tex2" [ 0.5 0.64 0.7 ]')
w('  Material "diffuse" "texture reflectance" "tiles"')
w(quad([(-b, 0, -b), (b, 0, -b), (b, 0, b), (-b, 0, b)], [(0, 0), (1, 0), (1, 1), (0, 1)]))
w("AttributeEnd")
w("AttributeBegin  # the pool walls, floor to rim")
w('  Material "diffuse" "rgb reflectance" [ 0.55 0.68 0.72 ]')
w(quad([(-b, 0, -b), (-b, RIM, -b), (b, RIM, -b), (b, 0, -b)]))
w(quad([(-b, 0, b), (b, 0, b), (b, RIM, b), (-b, RIM, b)]))
w(quad([(-b, 0, -b), (-b, 0, b), (-b, RIM, b), (-b, RIM, -b)]))
w(quad([(b, 0, -b), (b, RIM, -b), (b, RIM, b), (b, 0, b)]))
w("AttributeEnd")
w("AttributeBegin  # the deck around the pool, a frame of four quads")
w('  Material "diffuse" "rgb reflectance" [ 0.45 0.42 0.38 ]')
D = 4.0
w(quad([(-D, RIM, -D), (-D, RIM, -b), (D, RIM, -b), (D, RIM, -D)]))
w(quad([(-D, RIM, b), (-D, RIM, D), (D, RIM, D), (D, RIM, b)]))
w(quad([(-D, RIM, -b), (-D, RIM, b), (-b, RIM, b), (-b, RIM, -b)]))
w(quad([(b, RIM, -b), (b, RIM, b), (D, RIM, b), (D, RIM, -b)]))
w("AttributeEnd")
# The water surface.
P, N, idx = [], [], []
for j in range(GRID + 1):
    for i in range(GRID + 1):
        x, z = -b + 2 * b * i / GRID, -b + 2 * b * j / GRID
        y, dx, dz = height(x, z)
        n = (-dx, 1.0, -dz)
        ln = math.sqrt(sum(c * c for c in n))
        P.append((x, y, z))
        N.append(tuple(c / ln for c in n))
for j in range(GRID):
    for i in range(GRID):
        v = j * (GRID + 1) + i
        idx += [v, v + GRID + 1, v + 1, v + 1, v + GRID + 1, v + GRID + 2]
w("AttributeBegin  # the water surface")
w('  Material "dielectric" "float eta" %g' % ETA)
w('  Shape "trianglemesh"')
w('    "integer indices" [')
for k in range(0, len(idx), 24):
    w("      " + " ".join(map(str, idx[k:k + 24])))
w("    ]")
w('    "point3 P" [')
for k in range(0, len(P), 6):
    w("      " + "  ".join("%.5f %.5f %.5f" % p for p in P[k:k + 6]))
w("    ]")
w('    "normal N" [')
for k in range(0, len(N), 6):
    w("      " + "  ".join("%.5f %.5f %.5f" % n for n in N[k:k + 6]))
w("    ]")
w("AttributeEnd")

here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "water-caustic.pbrt")
open(path, "w").write("\n".join(L) + "\n")
print("wrote", path, "%d triangles, summed curvature %.2f /m" % (2 * GRID * GRID, curv))
