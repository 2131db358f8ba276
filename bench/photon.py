#!/usr/bin/env python3
"""Photon mapping against path and light tracing at equal time, on caustic scenes.

usage: /work/.pyvenv/bin/python bench/photon.py [--scenes volumetric-caustic water-caustic]
           [--seconds 30] [--ref-seconds 600] [--threads 2] [--workdir DIR] [--no-build]

(python3 with numpy and OpenEXR.) For each scene (a name: scenes/<name>.pbrt, or a path
to a .pbrt file, relative to the repository root or absolute):

1. The reference: the scene as written (Integrator "sppm") rendered for --ref-seconds with
   seed 1000, cached in --workdir as <scene>-ref-<hash>.exr, the hash that of the scene
   file's text: a changed scene gets a new reference; delete the file to render it again.
   It is made by SPPM itself (no other integrator gets these caustics to converge in
   minutes), so its own remaining noise and its radius bias count in every relMSE alike.
2. Equal time: `prism render --time <--seconds> --spp 1048576` with seed 0, so that the
   time limit is what stops each render (SPPM checks it after each iteration, so it may
   run up to one iteration longer: the table shows the render's own seconds), with
   - sppm: the scene as written;
   - volpath if the scene uses participating media, else path: the scene with its
     Integrator line replaced (same maxdepth);
   - lightpath: the same, kept only if prism accepts the scene (it refuses media; the
     refusal is printed as a note).
   The variants are written into --workdir, so a scene that names other files (textures,
   PLY meshes) by relative paths cannot be used here.
3. A markdown table: render seconds and spp (SPPM: iterations) from prism's summary line;
   relMSE against the reference (mean over pixels and RGB channels of
   (a - b)^2 / (b^2 + 0.01), as the peers' compare.py); that relMSE over SPPM's; the same
   without the worst 0.1 % of the pixels (each pixel's error the mean over its channels)
   and over SPPM's; the mean Rec.709 luminance over the reference's (the bias check); and
   SPPM's photons per second from its "photons: N emitted (X M/s ...)" line. Every number
   also goes into <workdir>/results-<date>.json.

The trimmed relMSE is there because a few samples can decide the plain one. In the water
caustic the light's glints in the waves (camera -> water -> light: a reflection sampled
with probability F and weight 1, so a sample worth the light's whole radiance) reach a
handful of pixels per render, for SPPM as for path tracing (photons do not help a camera
path that ends on a light), and one such pixel in a 30 s SPPM image can outweigh the rest
of its error. Leaving out the worst 0.1 % of the pixels (77 of 320x240) removes them; but it
also removes a path tracer's fireflies where they are that few (volpath's on the fog's
cone after a few seconds), which are its real error there: read the two together.

prism is built first (`cargo build --release -q`) unless --no-build. With 2 threads and
the defaults a run takes about (2 or 3) x --seconds per scene, plus the references once.
"""
import argparse
import datetime
import hashlib
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import OpenEXR

BENCH = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(BENCH)
PRISM = os.path.join(REPO, 'target', 'release', 'prism')
SCENES = ['volumetric-caustic', 'water-caustic']
SEED, REF_SEED = 0, 1000
MAX_SPP = 1 << 20  # so that --time is what stops every render
TRIM = 0.001  # the trimmed relMSE leaves out this fraction of pixels, the worst
SUMMARY = re.compile(r'rendered (\d+)x(\d+), (\d+) samples \((\d+) spp(, interrupted)?\) '
                     r'in ([\d.]+) s')
PHOTONS = re.compile(r'photons: (\d+) emitted \(([\d.]+) M/s over ([\d.]+) s')
INTEGRATOR = re.compile(r'^Integrator\s+"(\w+)"')
MAXDEPTH = re.compile(r'"integer maxdepth"\s*\[?\s*(\d+)')


def scene_path(name):
    if name.endswith('.pbrt'):
        return name if os.path.isabs(name) else os.path.join(REPO, name)
    return os.path.join(REPO, 'scenes', f'{name}.pbrt')


def integrator_statement(lines):
    """(first, end): the lines of the scene's Integrator statement, its parameters
    possibly continued on following lines."""
    for i, line in enumerate(lines):
        if INTEGRATOR.match(line):
            j = i + 1
            while j < len(lines) and lines[j].lstrip().startswith('"'):
                j += 1
            return i, j
    sys.exit('no Integrator statement')


def variant(src, integrator, out):
    """The scene with its Integrator replaced by `integrator` at the same maxdepth."""
    lines = src.splitlines()
    i, j = integrator_statement(lines)
    m = MAXDEPTH.search(' '.join(lines[i:j]))
    depth = int(m.group(1)) if m else 5
    lines[i:j] = [f'Integrator "{integrator}" "integer maxdepth" {depth}  # bench/photon.py']
    with open(out, 'w') as f:
        f.write('\n'.join(lines) + '\n')
    return out


def uses_media(src):
    return any(l.lstrip().startswith('MakeNamedMedium') for l in src.splitlines())


def render(scene_file, out, seconds, threads, seed):
    """Runs prism; returns its numbers, or None with the error if it refused the scene."""
    cmd = [PRISM, 'render', scene_file, '-o', out, '--spp', str(MAX_SPP), '--time',
           f'{seconds:g}', '--threads', str(threads), '--seed', str(seed)]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if p.returncode:
        return None, p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f'exit {p.returncode}'
    text = p.stdout + p.stderr
    m = SUMMARY.search(text)
    if not m:
        sys.exit(f'no summary line in prism output for {scene_file}:\n{text[-2000:]}')
    r = {'seconds': float(m.group(6)), 'spp': int(m.group(4)), 'samples': int(m.group(3)),
         'process_seconds': wall, 'photons_per_s': None, 'photons': None}
    m = PHOTONS.search(text)
    if m:
        r['photons'] = int(m.group(1))
        r['photons_per_s'] = float(m.group(2)) * 1e6
    return r, None


def load(path):
    ch = OpenEXR.File(path).channels()
    if 'RGB' in ch:
        return np.array(ch['RGB'].pixels, dtype=np.float64)
    return np.stack([np.array(ch[c].pixels, dtype=np.float64) for c in 'RGB'], -1)


def lum(x):
    return float((x @ [0.2126, 0.7152, 0.0722]).mean())


def compare(image, ref):
    a, b = load(image), load(ref)
    if a.shape != b.shape:
        sys.exit(f'{image}: {a.shape} against the reference {b.shape}')
    e = ((a - b) ** 2 / (b ** 2 + 0.01)).mean(-1).ravel()
    keep = np.sort(e)[:e.size - int(np.ceil(e.size * TRIM))]
    return {'relmse': float(e.mean()), 'relmse_trimmed': float(keep.mean()),
            'lum_ratio': lum(a) / lum(b)}


def reference(name, path, src, a):
    digest = hashlib.sha256(src.encode()).hexdigest()[:10]
    ref = os.path.join(a.workdir, f'{name}-ref-{digest}.exr')
    meta = ref[:-4] + '.json'
    if os.path.exists(ref) and os.path.exists(meta):
        with open(meta) as f:
            info = json.load(f)
        print(f'{name}: cached reference {ref} ({info["spp"]} iterations, '
              f'{info["seconds"]:.0f} s)', file=sys.stderr)
        return ref, info
    print(f'{name}: rendering the reference (sppm, {a.ref_seconds:g} s)', file=sys.stderr)
    info, err = render(path, ref, a.ref_seconds, a.threads, REF_SEED)
    if info is None:
        sys.exit(f'{name}: the reference failed: {err}')
    with open(meta, 'w') as f:
        json.dump(info, f)
    return ref, info


def parse_common(p, seconds, ref_seconds):
    """The options every photon benchmark takes, parsed; the work directory made and
    prism built (unless --no-build)."""
    p.add_argument('--seconds', type=float, default=seconds, help='each equal-time render')
    p.add_argument('--ref-seconds', type=float, default=ref_seconds, help='each reference, once')
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--workdir', default='/tmp/prism-photon-bench')
    p.add_argument('--no-build', action='store_true')
    a = p.parse_args()
    os.makedirs(a.workdir, exist_ok=True)
    if not a.no_build:
        print('building prism (cargo build --release -q)', file=sys.stderr)
        subprocess.run(['cargo', 'build', '--release', '-q'], cwd=REPO, check=True)
    if not os.access(PRISM, os.X_OK):
        sys.exit(f'{PRISM} not found: build prism first (cargo build --release)')
    return a


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--scenes', nargs='+', default=SCENES,
                   help='names (scenes/<name>.pbrt) or .pbrt paths')
    a = parse_common(p, seconds=30.0, ref_seconds=600.0)

    rows, notes, refs = [], [], {}
    for scene in a.scenes:
        path = scene_path(scene)
        name = os.path.splitext(os.path.basename(path))[0]
        with open(path) as f:
            src = f.read()
        lines = src.splitlines()
        i, _ = integrator_statement(lines)
        if INTEGRATOR.match(lines[i]).group(1) != 'sppm':
            sys.exit(f'{path}: its Integrator is not "sppm"')
        ref, ref_info = reference(name, path, src, a)
        refs[name] = {'file': ref, **ref_info}
        w = lambda tag: os.path.join(a.workdir, f'{name}-{tag}')  # noqa: E731
        runs = [('sppm', path), ('volpath' if uses_media(src) else 'path', None),
                ('lightpath', None)]
        sppm = None
        for integ, file in runs:
            if file is None:
                file = variant(src, integ, w(f'{integ}.pbrt'))
            print(f'{name}: {integ}, {a.seconds:g} s', file=sys.stderr)
            r, err = render(file, w(f'{integ}.exr'), a.seconds, a.threads, SEED)
            if r is None:
                if integ == 'sppm':
                    sys.exit(f'{name}: sppm failed: {err}')
                notes.append(f'{name}: prism refused {integ}: {err}')
                continue
            c = compare(w(f'{integ}.exr'), ref)
            if integ == 'sppm':
                sppm = c
            row = {'scene': name, 'integrator': integ, **r, **c,
                   'relmse_over_sppm': c['relmse'] / sppm['relmse'],
                   'relmse_trimmed_over_sppm': c['relmse_trimmed'] / sppm['relmse_trimmed']}
            rows.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)

    print(f'\nEqual time: --time {a.seconds:g} s each, {a.threads} threads, seed {SEED}; '
          f'references: SPPM, seed {REF_SEED}, '
          + ', '.join(f'{n} {v["spp"]} iterations in {v["seconds"]:.0f} s' for n, v in refs.items())
          + '.\n')
    print('| scene | integrator | seconds | spp done | relMSE | relMSE / sppm | '
          f'relMSE w/o worst {100 * TRIM:g} % px | its / sppm | lum/ref | photons/s |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for r in rows:
        pps = '-' if r['photons_per_s'] is None else f'{r["photons_per_s"] / 1e6:.2f} M'
        print(f'| {r["scene"]} | {r["integrator"]} | {r["seconds"]:.1f} | {r["spp"]} | '
              f'{r["relmse"]:.3e} | {r["relmse_over_sppm"]:.3g} | {r["relmse_trimmed"]:.3e} | '
              f'{r["relmse_trimmed_over_sppm"]:.3g} | {r["lum_ratio"]:.4f} | '
              f'{pps} |')
    for n in notes:
        print(f'\nNote: {n}')
    out = os.path.join(a.workdir, f'results-{datetime.date.today().isoformat()}.json')
    with open(out, 'w') as f:
        json.dump({'args': vars(a), 'references': refs, 'rows': rows, 'notes': notes}, f,
                  indent=1)
    print(f'\n(saved {out})')


if __name__ == '__main__':
    main()
