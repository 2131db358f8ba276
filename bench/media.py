#!/usr/bin/env python3
"""Participating media: prism's volpath against Mitsuba 3's volpath, for speed and error.

usage: PEERS_PYTHON=$V $V bench/media.py   (V: the peers' venv python, ../shared/peers/README.md)
       [--scenes cornell-fog smoke] [--spp 64]
           [--ref-spp 512] [--runs 3] [--threads 2] [--res 256] [--no-build]

Scenes:
- cornell-fog: the peer harness's scene (a homogeneous medium filling the box and holding the
  camera); its reference is the harness's 4096-spp Mitsuba image, refs/cornell-fog.exr.
- smoke: a heterogeneous smoke plume (a density grid made here, `smoke_density`) standing in
  the empty Cornell box under its ceiling light and shadowing the floor. prism reads it as a
  pbrt-v4 "uniformgrid" medium bounded by an "interface" box; Mitsuba as a "heterogeneous"
  medium whose sigma_t is a "gridvolume" read from a .vol file written here, bounded by a
  cube with a "null" BSDF. The reference is Mitsuba llvm_ad_spectral at --ref-spp (cached in
  the work directory; delete it to re-render).

Per scene, interleaved and best of --runs: prism's whole `prism render` process and Mitsuba
llvm_ad_spectral's render call at --spp (Msamples/s = res^2 spp / s), the mean-luminance ratio
of each 64-spp image to the reference, and the relMSE at equal time: prism is given Mitsuba's
render time (`--time`) and both images are compared with the reference (compare.py's relMSE).
prism renders each scene twice: as written (pbrt-v4's filter importance sampling, one pixel
per sample) and with `Film "rgb" "bool splat" true` (Mitsuba's reconstruction, which the
reference and Mitsuba's images use: a sample adds to every pixel its filter reaches).
Prints a markdown table and one JSON line per scene.

Grid conventions (checked in both renderers' sources): pbrt-v4's uniformgrid and Mitsuba's
gridvolume store x fastest, then y, then z, over the box p0..p1 (Mitsuba: the unit cube under
to_world), with values at voxel centres, trilinearly interpolated. They differ outside the
outermost voxel centres (pbrt-v4 interpolates towards zero, Mitsuba clamps), so the plume's
grid is zero on its two outer voxel layers and the renderers see the same density.
pbrt-v4 scales sigma_a and sigma_s by the density; Mitsuba takes sigma_t = scale * density
and an albedo: sigma_t = (sigma_a + sigma_s) * scale, albedo = sigma_s / (sigma_a + sigma_s).
"""
import argparse
import json
import os
import struct
import subprocess
import sys
import time

import numpy as np

BENCH = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(BENCH)
PRISM = os.path.join(REPO, 'target', 'release', 'prism')
PEERS = os.environ.get('PRISM_PEERS', os.path.join(REPO, '..', 'shared', 'peers'))
LIBLLVM = '/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1'

# The plume: grid resolution, its box in world space (inside the Cornell box, on the
# floor), and its scattering coefficients (per metre at density 1, grey).
SMOKE = {'res': (48, 64, 48), 'p0': (-0.45, -0.99, -0.45), 'p1': (0.45, 0.6, 0.45),
         'sigma_a': 4.0, 'sigma_s': 36.0, 'scale': 1.0, 'seed': 7}


def smoke_density(res, seed):
    """A rising plume, (nz, ny, nx) float32 in [0, 1]: a column that meanders and widens
    with height, thinning towards the top, modulated by smooth value noise; zero on the two
    outer voxel layers."""
    nx, ny, nz = res
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid((np.arange(nz) + 0.5) / nz, (np.arange(ny) + 0.5) / ny,
                          (np.arange(nx) + 0.5) / nx, indexing='ij')
    cx = 0.5 + 0.12 * np.sin(6.0 * y + 0.5)
    cz = 0.5 + 0.10 * np.cos(4.5 * y)
    radius = 0.07 + 0.28 * y
    d2 = ((x - cx) ** 2 + (z - cz) ** 2) / radius ** 2
    column = np.exp(-2.0 * d2) * (1.0 - 0.7 * y) * np.clip(y * 12.0, 0.0, 1.0)
    # Value noise: a coarse random lattice, upsampled trilinearly.
    coarse = rng.random((7, 9, 7))

    def upsample(a, shape):
        out = a
        for axis, n in enumerate(shape):
            m = out.shape[axis]
            t = (np.arange(n) + 0.5) / n * (m - 1)
            i = np.minimum(t.astype(int), m - 2)
            f = (t - i).reshape([-1 if k == axis else 1 for k in range(3)])
            out = np.take(out, i, axis=axis) * (1 - f) + np.take(out, i + 1, axis=axis) * f
        return out

    noise = upsample(coarse, (nz, ny, nx))
    d = column * (0.35 + 0.65 * noise) ** 2
    d[:2], d[-2:], d[:, :2], d[:, -2:], d[:, :, :2], d[:, :, -2:] = 0, 0, 0, 0, 0, 0
    return (d / d.max()).astype(np.float32)


def write_vol(path, d, p0, p1):
    """Mitsuba's .vol grid: 'VOL' 3, float32 encoding, resolution, 1 channel, bounding box,
    then the values with x fastest."""
    nz, ny, nx = d.shape
    with open(path, 'wb') as f:
        f.write(b'VOL' + bytes([3]))
        f.write(struct.pack('<i', 1))
        f.write(struct.pack('<3i', nx, ny, nz))
        f.write(struct.pack('<i', 1))
        f.write(struct.pack('<6f', *p0, *p1))
        f.write(d.astype('<f4').tobytes())


def nums(v):
    return ' '.join(f'{x:.6g}' for x in v)


def cornell_meshes():
    """The Cornell box of the harness without its two boxes: (name, material, V, F)."""
    sys.path.insert(0, PEERS)
    import scenes
    s = scenes.build('cornell')
    keep = [m for m in s['meshes'] if m['name'] not in ('large-box', 'small-box')]
    return s, keep


def smoke_pbrt(a, density):
    s, meshes = cornell_meshes()
    cam = s['camera']
    m = SMOKE
    nx, ny, nz = m['res']
    lines = [
        '# bench/media.py: a smoke plume in the Cornell box (generated; do not edit)',
        'Scale -1 1 1',
        f'LookAt {nums(cam["origin"])}  {nums(cam["target"])}  {nums(cam["up"])}',
        f'Camera "perspective" "float fov" {cam["fov"]}',
        f'Film "rgb" "integer xresolution" {a.res} "integer yresolution" {a.res} '
        '"string filename" "smoke.exr"',
        'PixelFilter "gaussian" "float sigma" 0.5 "float xradius" 1.5 "float yradius" 1.5',
        f'Sampler "independent" "integer pixelsamples" {a.spp}',
        f'Integrator "volpath" "integer maxdepth" {a.maxdepth}',
        'WorldBegin',
    ]
    for name, mat in s['materials'].items():
        if mat['type'] == 'diffuse':
            lines.append(f'MakeNamedMaterial "{name}" "string type" "diffuse" '
                         f'"rgb reflectance" [ {nums(mat["rgb"])} ]')
    for mesh in meshes:
        lines.append('AttributeBegin')
        lines.append(f'  NamedMaterial "{mesh["material"]}"')
        if mesh['emission'] is not None:
            lines.append(f'  AreaLightSource "diffuse" "rgb L" [ {nums(mesh["emission"])} ]')
        lines.append(f'  Shape "trianglemesh" "integer indices" [ {nums(mesh["F"].ravel())} ]')
        lines.append(f'    "point3 P" [ {nums(mesh["V"].ravel())} ]')
        lines.append('AttributeEnd')
    lines += [
        f'MakeNamedMedium "smoke" "string type" "uniformgrid"',
        f'  "integer nx" {nx} "integer ny" {ny} "integer nz" {nz}',
        f'  "point3 p0" [ {nums(m["p0"])} ] "point3 p1" [ {nums(m["p1"])} ]',
        f'  "spectrum sigma_a" [ 200 {m["sigma_a"]} 900 {m["sigma_a"]} ]',
        f'  "spectrum sigma_s" [ 200 {m["sigma_s"]} 900 {m["sigma_s"]} ]',
        f'  "float scale" {m["scale"]} "float g" 0',
        '  "float density" [',
    ]
    flat = density.ravel()
    for i in range(0, flat.size, 16):
        lines.append('    ' + ' '.join(f'{v:.5g}' for v in flat[i:i + 16]))
    (x0, y0, z0), (x1, y1, z1) = m['p0'], m['p1']
    box = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
           (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (0, 4, 7, 3), (1, 2, 6, 5)]
    tris = [t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]
    lines += [
        '  ]',
        'AttributeBegin',
        '  MediumInterface "smoke" ""',
        '  Material "interface"',
        f'  Shape "trianglemesh" "integer indices" [ {nums(np.ravel(tris))} ]',
        f'    "point3 P" [ {nums(np.ravel(box))} ]',
        'AttributeEnd',
    ]
    return '\n'.join(lines) + '\n'


MITSUBA_SMOKE = r'''
import json, os, sys, time
a = json.loads(sys.argv[1])
os.environ.setdefault('DRJIT_LIBLLVM_PATH', a['libllvm'])
sys.path.insert(0, a['peers'])
import drjit as dr, mitsuba as mi
dr.set_thread_count(a['threads'])
mi.set_variant(a['variant'])
import scenes
s = scenes.build('cornell')
T = mi.ScalarTransform4f
cam = s['camera']
d = {'type': 'scene',
     'integrator': {'type': 'volpath', 'max_depth': a['maxdepth'] + 1},
     'sensor': {'type': 'perspective', 'fov': cam['fov'], 'fov_axis': 'smaller',
                'near_clip': cam['near'], 'far_clip': cam['far'],
                'to_world': T().look_at(cam['origin'], cam['target'], cam['up']),
                'sampler': {'type': 'independent', 'sample_count': a['spp']},
                'film': {'type': 'hdrfilm', 'width': a['res'], 'height': a['res'],
                         'pixel_format': 'rgb', 'component_format': 'float32',
                         'rfilter': {'type': 'gaussian', 'stddev': cam['filter_sigma']}}}}
for i, m in enumerate(s['meshes']):
    if m['name'] in ('large-box', 'small-box'):
        continue
    mat = s['materials'][m['material']]
    props = mi.Properties()
    props['bsdf'] = mi.load_dict({'type': 'twosided', 'bsdf': {
        'type': 'diffuse', 'reflectance': {'type': 'rgb', 'value': mat['rgb']}}})
    if m['emission'] is not None:
        props['emitter'] = mi.load_dict({'type': 'area',
                                         'radiance': {'type': 'rgb', 'value': m['emission']}})
    me = mi.Mesh(m['name'], len(m['V']), len(m['F']), props)
    p = mi.traverse(me)
    p['vertex_positions'] = m['V'].ravel().astype('float32')
    p['faces'] = m['F'].ravel().astype('uint32')
    p.update()
    d[f'{i:02d}-{m["name"]}'] = me
sm = a['smoke']
p0, p1 = sm['p0'], sm['p1']
centre = [(u + v) / 2 for u, v in zip(p0, p1)]
half = [(v - u) / 2 for u, v in zip(p0, p1)]
size = [v - u for u, v in zip(p0, p1)]
st = (sm['sigma_a'] + sm['sigma_s']) * sm['scale']
medium = {'type': 'heterogeneous', 'scale': st, 'albedo': sm['sigma_s'] / (sm['sigma_a'] + sm['sigma_s']),
          'phase': {'type': 'isotropic'},
          'sigma_t': {'type': 'gridvolume', 'filename': a['vol'],
                      'to_world': T().translate(p0).scale(size)}}
d['smoke-boundary'] = {'type': 'cube', 'bsdf': {'type': 'null'}, 'interior': medium,
                       'to_world': T().translate(centre).scale(half)}
scene = mi.load_dict(d)
extra = {}
if a['variant'].startswith('llvm'):
    t = time.perf_counter()
    dr.eval(mi.render(scene, spp=a['spp'], seed=a['seed'] + 7919))
    dr.sync_thread()
    extra['seconds_render_cold'] = time.perf_counter() - t
t = time.perf_counter()
img = mi.render(scene, spp=a['spp'], seed=a['seed'])
dr.eval(img)
dr.sync_thread()
t = time.perf_counter() - t
mi.Bitmap(img).write(a['out'])
print(json.dumps(dict(seconds_render=t, **extra)))
'''


def venv_python():
    return os.environ.get('PEERS_PYTHON', sys.executable)


def run_mitsuba(scene, a, spp, out, seed, variant='llvm_ad_spectral'):
    if scene == 'cornell-fog':
        cmd = [venv_python(), os.path.join(PEERS, 'render_mitsuba.py'), '--scene', scene,
               '--spp', str(spp), '--res', str(a.res), '--maxdepth', str(a.maxdepth),
               '--threads', str(a.threads), '--seed', str(seed), '--out', out,
               '--variant', variant]
    else:
        args = {'libllvm': LIBLLVM, 'peers': PEERS, 'threads': a.threads, 'variant': variant,
                'maxdepth': a.maxdepth, 'spp': spp, 'res': a.res, 'seed': seed, 'out': out,
                'vol': os.path.join(a.workdir, 'smoke.vol'), 'smoke': SMOKE}
        cmd = [venv_python(), '-c', MITSUBA_SMOKE, json.dumps(args)]
    p = subprocess.run(cmd, cwd=PEERS, capture_output=True, text=True)
    if p.returncode:
        sys.exit(f'Mitsuba failed on {scene}:\n{p.stderr[-3000:]}')
    return json.loads(p.stdout.strip().splitlines()[-1])['seconds_render']


def run_prism(scene_file, a, spp, out, seconds=None):
    cmd = [PRISM, 'render', scene_file, '--spp', str(spp), '--threads', str(a.threads),
           '--resolution', f'{a.res}x{a.res}', '--seed', '0', '-q', '-o', out]
    if seconds is not None:
        cmd += ['--time', f'{seconds:.4f}']
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    t = time.perf_counter() - t
    if p.returncode:
        sys.exit(f'prism failed on {scene_file}:\n{p.stderr[-3000:]}')
    return t


def compare(image, ref):
    p = subprocess.run([venv_python(), os.path.join(PEERS, 'compare.py'), image, ref],
                       capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--scenes', nargs='+', default=['cornell-fog', 'smoke'],
                   choices=['cornell-fog', 'smoke'])
    p.add_argument('--spp', type=int, default=64)
    p.add_argument('--ref-spp', type=int, default=512, help='smoke reference (Mitsuba)')
    p.add_argument('--runs', type=int, default=3)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--res', type=int, default=256)
    p.add_argument('--maxdepth', type=int, default=8)
    p.add_argument('--workdir', default=os.path.join(BENCH, 'out', 'media'))
    p.add_argument('--no-build', action='store_true')
    a = p.parse_args()
    os.makedirs(a.workdir, exist_ok=True)
    if not a.no_build:
        print('building prism (cargo build --release -q)', file=sys.stderr)
        subprocess.run(['cargo', 'build', '--release', '-q'], cwd=REPO, check=True)

    rows = []
    for scene in a.scenes:
        w = lambda name: os.path.join(a.workdir, f'{scene}-{name}')  # noqa: E731
        if scene == 'cornell-fog':
            scene_file = os.path.join(PEERS, 'scenes', 'cornell-fog.pbrt')
            ref = os.path.join(PEERS, 'refs', 'cornell-fog.exr')
        else:
            density = smoke_density(SMOKE['res'], SMOKE['seed'])
            write_vol(os.path.join(a.workdir, 'smoke.vol'), density, SMOKE['p0'], SMOKE['p1'])
            scene_file = os.path.join(a.workdir, 'smoke.pbrt')
            with open(scene_file, 'w') as f:
                f.write(smoke_pbrt(a, density))
            ref = w('ref.exr')
            if not os.path.exists(ref):
                print(f'rendering the smoke reference (Mitsuba, {a.ref_spp} spp)',
                      file=sys.stderr)
                run_mitsuba(scene, a, a.ref_spp, ref, seed=1000)
        prism_t, mitsuba_t = [], []
        for _ in range(a.runs):
            prism_t.append(run_prism(scene_file, a, a.spp, w('prism.exr')))
            mitsuba_t.append(run_mitsuba(scene, a, a.spp, w('mitsuba.exr'), seed=0))
        tp, tm = min(prism_t), min(mitsuba_t)
        cp, cm = compare(w('prism.exr'), ref), compare(w('mitsuba.exr'), ref)
        # Equal time: prism gets Mitsuba's render time, process start-up included.
        run_prism(scene_file, a, 1 << 20, w('prism-equal-time.exr'), seconds=tm)
        ce = compare(w('prism-equal-time.exr'), ref)
        # The same with Mitsuba's reconstruction (prism's Film "bool splat"): samples
        # splatted over the filter's footprint, so the error is measured on equal terms.
        splat_file = w('splat.pbrt')
        with open(scene_file) as f:
            src = f.read()
        if 'Film "rgb"' not in src:
            sys.exit(f'{scene_file}: no Film "rgb" to splat')
        with open(splat_file, 'w') as f:
            f.write(src.replace('Film "rgb"', 'Film "rgb" "bool splat" true', 1))
        splat_t = min(run_prism(splat_file, a, a.spp, w('prism-splat.exr')) for _ in range(a.runs))
        cs = compare(w('prism-splat.exr'), ref)
        run_prism(splat_file, a, 1 << 20, w('prism-splat-equal-time.exr'), seconds=tm)
        cse = compare(w('prism-splat-equal-time.exr'), ref)
        n = a.res * a.res * a.spp / 1e6
        row = {'scene': scene, 'prism_s': tp, 'mitsuba_s': tm, 'prism_msps': n / tp,
               'mitsuba_msps': n / tm, 'ratio': tm / tp,
               'prism_lum_ratio': cp['lum_ratio'], 'mitsuba_lum_ratio': cm['lum_ratio'],
               'prism_relmse_equal_spp': cp['relmse'], 'mitsuba_relmse': cm['relmse'],
               'prism_relmse_equal_time': ce['relmse'],
               'prism_splat_msps': n / splat_t, 'prism_splat_lum_ratio': cs['lum_ratio'],
               'prism_splat_relmse_equal_spp': cs['relmse'],
               'prism_splat_relmse_equal_time': cse['relmse'], 'prism_runs': prism_t,
               'mitsuba_runs': mitsuba_t}
        rows.append(row)
        print(json.dumps(row), flush=True)
    print('\n| scene | prism Msamples/s | Mitsuba llvm Msamples/s | ratio | prism lum/ref | '
          'Mitsuba lum/ref | relMSE equal spp (prism / prism splat / Mitsuba) | '
          'relMSE at Mitsuba\'s time (prism / prism splat) |')
    print('|---|---|---|---|---|---|---|---|')
    for r in rows:
        print(f'| {r["scene"]} | {r["prism_msps"]:.3f} | {r["mitsuba_msps"]:.3f} | '
              f'{r["ratio"]:.3f} | {r["prism_lum_ratio"]:.4f} | {r["mitsuba_lum_ratio"]:.4f} | '
              f'{r["prism_relmse_equal_spp"]:.3e} / {r["prism_splat_relmse_equal_spp"]:.3e} / '
              f'{r["mitsuba_relmse"]:.3e} | '
              f'{r["prism_relmse_equal_time"]:.3e} / {r["prism_splat_relmse_equal_time"]:.3e} |')


if __name__ == '__main__':
    main()
