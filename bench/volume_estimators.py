#!/usr/bin/env python3
"""Photon points against photon beams in media, at equal time, on the volumetric caustic.

usage: /work/.pyvenv/bin/python bench/volume_estimators.py [--seconds 20] [--seeds 3]
           [--ref-seconds 300] [--threads 2] [--workdir DIR] [--no-build]

(python3 with numpy and OpenEXR; the helpers are bench/photon.py's.) Two scenes:
scenes/volumetric-caustic.pbrt as written, and the same with its fog nine times thinner
("thin": sigma_s 0.04, sigma_a 0.002 per metre instead of 0.35 and 0.01). For each, the
reference is the scene as written (SPPM with the beam radiance estimate over points),
--ref-seconds long with seed 1000, cached in --workdir as photon.py does. Then every
variant below is rendered for --seconds with --seeds seeds (0, 1, ...), and the table
gives each variant's relMSE against the reference (mean over seeds, and its standard
error), the same without the worst 0.1 % of pixels, and the iterations done.

The variants change only the Integrator's volume estimator and its parameters; the
surface photons are the same in all (every photon path leaves its surface photons), so
the differences are the volume estimators' at their cost:
- points, radius 0.012 (the scene's), 0.02 and 0.03;
- beams, radius 0.02, 0.03 and 0.05, the first 5000 of the 1,000,000 photon paths of
  each pass leaving beams ("integer beampaths" 5000; all of them take 40x longer per
  pass).
"""
import argparse
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import photon  # noqa: E402

VARIANTS = [
    ('points r 0.012', '"float radius" 0.012'),
    ('points r 0.02', '"float radius" 0.02'),
    ('points r 0.03', '"float radius" 0.03'),
    ('beams r 0.02', '"float radius" 0.02 "string volumeestimator" "beams" "integer beampaths" 5000'),
    ('beams r 0.03', '"float radius" 0.03 "string volumeestimator" "beams" "integer beampaths" 5000'),
    ('beams r 0.05', '"float radius" 0.05 "string volumeestimator" "beams" "integer beampaths" 5000'),
]


def thin(src):
    out = src.replace('"rgb sigma_a" [ 0.01 0.01 0.01 ]', '"rgb sigma_a" [ 0.002 0.002 0.002 ]')
    out = out.replace('"rgb sigma_s" [ 0.35 0.35 0.35 ]', '"rgb sigma_s" [ 0.04 0.04 0.04 ]')
    if out.count('0.002 0.002 0.002') != 1 or out.count('0.04 0.04 0.04') != 1:
        sys.exit('the volumetric caustic no longer has the fog this script thins')
    return out


def with_params(src, params):
    """The scene with its Integrator's radius replaced by `params`."""
    lines = src.splitlines()
    i, j = photon.integrator_statement(lines)
    stmt = ' '.join(lines[i:j])
    stmt = re.sub(r'"float radius"\s*\[?\s*[\d.eE+-]+\s*\]?', '', stmt)
    lines[i:j] = [stmt + ' ' + params]
    return '\n'.join(lines) + '\n'


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--seeds', type=int, default=3)
    a = photon.parse_common(p, seconds=20.0, ref_seconds=300.0)
    with open(photon.scene_path('volumetric-caustic')) as f:
        dense = f.read()
    scenes = [('volumetric-caustic', dense), ('volumetric-caustic-thin', thin(dense))]
    rows = []
    for name, src in scenes:
        path = os.path.join(a.workdir, f'{name}.pbrt')
        with open(path, 'w') as f:
            f.write(src)
        ref, info = photon.reference(name, path, src, a)
        for label, params in VARIANTS:
            vfile = os.path.join(a.workdir, f'{name}-{label.replace(" ", "-")}.pbrt')
            with open(vfile, 'w') as f:
                f.write(with_params(src, params))
            errs, trimmed, its = [], [], []
            for seed in range(a.seeds):
                out = vfile[:-5] + f'-{seed}.exr'
                print(f'{name}: {label}, seed {seed}', file=sys.stderr, flush=True)
                r, err = photon.render(vfile, out, a.seconds, a.threads, seed)
                if r is None:
                    sys.exit(f'{vfile}: {err}')
                c = photon.compare(out, ref)
                errs.append(c['relmse'])
                trimmed.append(c['relmse_trimmed'])
                its.append(r['spp'])
            se = lambda v: np.std(v, ddof=1) / np.sqrt(len(v)) if len(v) > 1 else float('nan')  # noqa: E731
            rows.append((name, label, np.mean(errs), se(errs), np.mean(trimmed), se(trimmed),
                         np.mean(its)))
    print(f'\nEqual time: --time {a.seconds:g} s, {a.threads} threads, {a.seeds} seeds each; '
          'references: the scenes as written (points, radius 0.012), seed 1000, '
          f'{a.ref_seconds:g} s.\n')
    print('| scene | estimator | relMSE (mean +- s.e.) | w/o worst 0.1 % px | iterations |')
    print('|---|---|---|---|---|')
    for name, label, e, s, t, st, it in rows:
        print(f'| {name} | {label} | {e:.3e} +- {s:.1e} | {t:.3e} +- {st:.1e} | {it:.1f} |')


if __name__ == '__main__':
    main()
