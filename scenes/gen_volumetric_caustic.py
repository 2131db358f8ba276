#!/usr/bin/env python3
"""Writes scenes/volumetric-caustic.pbrt: the cone of light a glass ball focuses through
fog, after Bitterli's "volumetric-caustic" test scene (a Cornell-like box filled with a
scattering gas, a glass sphere hanging under a tiny ceiling light).

A 2 x 2 x 2 m box (floor at y = 0, open towards the camera) is filled with a homogeneous,
slightly forward-scattering fog; a smooth glass ball (eta 1.5) hangs under a small square
area light. The ball is a thick lens: it throws a shadow through the fog and, inside that
shadow, a bright cone of light that narrows to a focus near the floor and lands on it as a
small, hot spot. Light that reaches the eye by light -> glass -> glass -> fog -> camera has
no path a path tracer can connect (the glass blocks every shadow ray), so the cone is a
volumetric caustic: photon mapping renders it, volpath only by hitting the light by chance.
Run: python3 scenes/gen_volumetric_caustic.py
"""
import math
import os

BOX = 1.0  # half width of the box: x, z in [-1, 1], y in [0, 2]
FOG_S, FOG_A, FOG_G = 0.35, 0.01, 0.0  # per metre; Henyey-Greenstein g (isotropic)
BALL_R = 0.3
BALL = (0.0, 1.25, 0.0)
LIGHT_Y = 1.98
LIGHT_HALF = 0.02  # 4 cm square light
LIGHT_L = (5000.0, 3900.0, 2500.0)  # warm white; the 4 cm square emits about 20 W
SHADE_HALF, SHADE_DEPTH = 0.12, 0.18  # a black open box around the light: a lamp shade
ETA = 1.5
# Ball lens: effective focal length n r / (2 (n - 1)) from the centre; the light's image.
F = ETA * BALL_R / (2 * (ETA - 1))
U = LIGHT_Y - BALL[1]
V = 1 / (1 / F - 1 / U)
FOCUS_Y = BALL[1] - V
RES = 256
RADIUS = 0.012  # initial gather radius: 0.6 % of the box
PHOTONS = 1000000
ITERS = 48


def quad(p0, p1, p2, p3):
    return ('  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]\n'
            '    "point3 P" [ %s ]' % "  ".join("%g %g %g" % p for p in (p0, p1, p2, p3)))


b = BOX
L = []
w = L.append
w("# The cone of light under a glass ball in fog (a volumetric caustic), written by")
w("# scenes/gen_volumetric_caustic.py after Bitterli's \"volumetric-caustic\" scene. A 2 m")
w("# Cornell-like box, open towards the camera, is filled with homogeneous fog (sigma_s %g,"
  % FOG_S)
w("# sigma_a %g per metre, g %g); a smooth glass ball (eta %g, radius %g m) hangs %.2f m"
  % (FOG_A, FOG_G, ETA, BALL_R, U))
d = SHADE_DEPTH - (2 * b - LIGHT_Y)  # light to the shade's rim
w("# under a %g cm square ceiling light in a black shade: a beam lit fully to %.0f degrees"
  % (200 * LIGHT_HALF, math.degrees(math.atan((SHADE_HALF - LIGHT_HALF) / d))))
w("# from the vertical, its penumbra out to %.0f (the ball fills %.0f degrees)."
  % (math.degrees(math.atan((SHADE_HALF + LIGHT_HALF) / d)), math.degrees(math.asin(BALL_R / U))))
w("# The ball casts a shadow through the lit fog and focuses the light into a bright cone")
w("# narrowing to y = %.2f m (thick-lens estimate), just above the floor, where it lands as"
  % FOCUS_Y)
w("# a hot spot. Only photon mapping finds this light quickly: a path tracer's shadow rays")
w("# from the fog stop at the glass. The ball is vacuum inside.")
w("# Render: prism render scenes/volumetric-caustic.pbrt -o volumetric-caustic.png")
w("#   (SPPM: %d iterations of %d photons, under a minute on 2 cores). With Integrator"
  % (ITERS, PHOTONS))
w('#   "volpath" and --time 60 instead, the cone is still a haze of fireflies.')
w('MakeNamedMedium "fog" "string type" "homogeneous" "rgb sigma_a" [ %g %g %g ]' % ((FOG_A,) * 3))
w('  "rgb sigma_s" [ %g %g %g ] "float scale" 1 "float g" %g' % (FOG_S, FOG_S, FOG_S, FOG_G))
w('MediumInterface "fog" "fog"  # the camera and every shape are in the fog')
w("LookAt 0 1.0 3.6  0 0.95 0  0 1 0")
w('Camera "perspective" "float fov" 38')
w('Film "rgb" "integer xresolution" %d "integer yresolution" %d' % (RES, RES))
w('  "string filename" "volumetric-caustic.exr"')
w('PixelFilter "gaussian" "float sigma" 0.5 "float xradius" 1.5 "float yradius" 1.5')
w('Sampler "independent" "integer pixelsamples" %d  # SPPM: the iterations' % ITERS)
w('Integrator "sppm" "integer maxdepth" 8 "integer photonsperiteration" %d "float radius" %g'
  % (PHOTONS, RADIUS))
w("WorldBegin")
w('MakeNamedMaterial "white" "string type" "diffuse" "rgb reflectance" [ 0.725 0.71 0.68 ]')
w('MakeNamedMaterial "red" "string type" "diffuse" "rgb reflectance" [ 0.63 0.065 0.05 ]')
w('MakeNamedMaterial "green" "string type" "diffuse" "rgb reflectance" [ 0.14 0.45 0.091 ]')
w("AttributeBegin  # floor, ceiling, back wall")
w('  NamedMaterial "white"')
w(quad((-b, 0, b), (b, 0, b), (b, 0, -b), (-b, 0, -b)))
w(quad((-b, 2 * b, -b), (b, 2 * b, -b), (b, 2 * b, b), (-b, 2 * b, b)))
w(quad((-b, 0, -b), (b, 0, -b), (b, 2 * b, -b), (-b, 2 * b, -b)))
w("AttributeEnd")
# pbrt's LookAt puts world +x on the image's left for this camera.
w("AttributeBegin  # left wall (x = +1 is on the image's left)")
w('  NamedMaterial "red"')
w(quad((b, 0, -b), (b, 0, b), (b, 2 * b, b), (b, 2 * b, -b)))
w("AttributeEnd")
w("AttributeBegin  # right wall")
w('  NamedMaterial "green"')
w(quad((-b, 0, b), (-b, 0, -b), (-b, 2 * b, -b), (-b, 2 * b, b)))
w("AttributeEnd")
w("AttributeBegin  # the light, facing down")
w('  AreaLightSource "diffuse" "rgb L" [ %g %g %g ]' % LIGHT_L)
w('  Material "diffuse" "rgb reflectance" [ 0 0 0 ]')
h = LIGHT_HALF
# Wound so that its normal (pbrt: (p0 - p2) x (p1 - p2)) points down, the side it lights.
w(quad((-h, LIGHT_Y, -h), (h, LIGHT_Y, -h), (h, LIGHT_Y, h), (-h, LIGHT_Y, h)))
w("AttributeEnd")
w("AttributeBegin  # the lamp shade, black, open at the bottom: a beam of about 30 degrees")
w('  Material "diffuse" "rgb reflectance" [ 0 0 0 ]')
a, yt = SHADE_HALF, 2 * b - 0.001
yb = yt - SHADE_DEPTH
w(quad((-a, yb, -a), (a, yb, -a), (a, yt, -a), (-a, yt, -a)))
w(quad((-a, yb, a), (a, yb, a), (a, yt, a), (-a, yt, a)))
w(quad((-a, yb, -a), (-a, yb, a), (-a, yt, a), (-a, yt, -a)))
w(quad((a, yb, -a), (a, yb, a), (a, yt, a), (a, yt, -a)))
w("AttributeEnd")
w("AttributeBegin  # the glass ball: vacuum inside, fog outside")
w('  MediumInterface "" "fog"')
w('  Material "dielectric" "float eta" %g' % ETA)
w("  Translate %g %g %g" % BALL)
w('  Shape "sphere" "float radius" %g' % BALL_R)
w("AttributeEnd")
w("AttributeBegin  # where the fog ends: the box and the camera inside, vacuum outside")
w('  Material "interface"')
w('  MediumInterface "fog" ""')
x0, y0, z0, x1, y1, z1 = -1.1 * b, -0.1, -1.1 * b, 1.1 * b, 2.1 * b, 5.0
box = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
       (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (0, 4, 7, 3), (1, 2, 6, 5)]
idx = [i for q in quads for i in (q[0], q[1], q[2], q[0], q[2], q[3])]
w('  Shape "trianglemesh" "integer indices" [ %s ]' % " ".join(map(str, idx)))
w('    "point3 P" [ %s ]' % "  ".join("%g %g %g" % p for p in box))
w("AttributeEnd")

here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "volumetric-caustic.pbrt")
open(path, "w").write("\n".join(L) + "\n")
print("wrote", path, "focus at y = %.3f m" % FOCUS_Y)
