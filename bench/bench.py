#!/usr/bin/env python3
"""Benchmark prism against Mitsuba 3 llvm_ad_spectral on the peer scenes.

usage: bench.py [--scenes cornell cornell-glass] [--runs 3] [--spp 64] [--threads 2]
                [--no-build] [--strict]

For each scene: best-of-N wall clock of the whole `prism render` process, best-of-N
`render_mitsuba.py --variant llvm_ad_spectral` (its render-call timing), and both 64-spp
images against the 4096-spp reference via compare.py. Prints a markdown table, writes it to
bench/out/results-<date>.md (plus a .json with every number) and checks the targets.

Harness: $PRISM_PEERS (default <repo>/../shared/peers). Its scripts run as subprocesses
under the peers venv: $PEERS_VENV (default <repo>/../.peers-venv). This script itself only
needs the standard library.
"""
import argparse
import datetime
import json
import os
import re
import shlex
import subprocess
import sys
import time

BENCH = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(BENCH)
OUT = os.path.join(BENCH, 'out')
PEERS = os.path.abspath(os.environ.get('PRISM_PEERS', os.path.join(REPO, '..', 'shared', 'peers')))
VENV = os.path.abspath(os.environ.get('PEERS_VENV', os.path.join(REPO, '..', '.peers-venv')))
VENV_PYTHON = os.path.join(VENV, 'bin', 'python')
PRISM = os.path.join(REPO, 'target', 'release', 'prism')
MITSUBA_VARIANT = 'llvm_ad_spectral'
LIBLLVM = '/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1'  # render_mitsuba.py's default
SEED = 0  # the peers' seed; the references use 1000
SPEED_TARGET = 1.0  # prism samples/s (whole process) / Mitsuba samples/s (render call)
LUM_TOLERANCE = 0.01  # |prism mean luminance / reference - 1|
SUMMARY = re.compile(r'rendered (\d+)x(\d+), (\d+) samples \((\d+) spp(, interrupted)?\) '
                     r'in ([\d.]+) s: ([\d.]+) Msamples/s, ([\d.]+) Mrays/s')


def fail(msg):
    """Exit with an error message (exit code 2: the benchmark could not run)."""
    print(f'bench.py: {msg}', file=sys.stderr)
    sys.exit(2)


def check_environment():
    """Exit with the exact setup command if the harness, venv or libLLVM is missing."""
    if not os.path.isfile(os.path.join(PEERS, 'render_mitsuba.py')):
        fail(f'peer harness not found at {PEERS} (set PRISM_PEERS)')
    setup = f'PEERS_VENV={shlex.quote(VENV)} bash {shlex.quote(os.path.join(PEERS, "setup.sh"))}'
    probe = ('import importlib.util as u; '
             'raise SystemExit(not (u.find_spec("mitsuba") and u.find_spec("numpy")))')
    llvm = os.environ.get('DRJIT_LIBLLVM_PATH', LIBLLVM)
    if not os.access(VENV_PYTHON, os.X_OK):
        fail(f'peers venv not found at {VENV}. Create it once with:\n  {setup}')
    if subprocess.run([VENV_PYTHON, '-c', probe]).returncode:
        fail(f'mitsuba/numpy missing in {VENV}. Install them with:\n  {setup}')
    if not os.path.exists(llvm):
        fail(f'{llvm} missing (needed by {MITSUBA_VARIANT}). Install it with:\n  {setup}')


def available_scenes():
    """Scenes that have both a pbrt file and a reference image in the harness."""
    names = [f[:-5] for f in os.listdir(os.path.join(PEERS, 'scenes')) if f.endswith('.pbrt')]
    return sorted(n for n in names if os.path.exists(reference(n)))


def scene_file(scene):
    """The harness's pbrt-v4 file of a scene (what prism renders)."""
    return os.path.join(PEERS, 'scenes', f'{scene}.pbrt')


def reference(scene):
    """The harness's 4096-spp reference image of a scene."""
    return os.path.join(PEERS, 'refs', f'{scene}.exr')


def scene_settings(scene):
    """(resolution, maxdepth) from the pbrt file, so Mitsuba renders what prism renders."""
    text = open(scene_file(scene)).read()

    def integer(name):
        m = re.search(rf'"integer {name}"\s+\[?\s*(\d+)', text)
        if not m:
            fail(f'{scene_file(scene)}: no "integer {name}"')
        return int(m.group(1))

    w, h = integer('xresolution'), integer('yresolution')
    if w != h:
        fail(f'{scene}: {w}x{h} is not square (render_mitsuba.py renders square images)')
    return w, integer('maxdepth')


def build():
    """cargo build --release -q in the repository."""
    print('building prism (cargo build --release -q)', file=sys.stderr)
    if subprocess.run(['cargo', 'build', '--release', '-q'], cwd=REPO).returncode:
        fail('cargo build failed')


def cpu_ticks():
    """(steal, total) jiffies of all CPUs from /proc/stat, or None where there is none."""
    try:
        with open('/proc/stat') as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice: inside user]
    if len(v) < 8:
        return None
    return v[7], sum(v[:8])


def steal_share(before, after):
    """Share of the machine's CPU time the hypervisor took between two cpu_ticks()."""
    if before is None or after is None or after[1] <= before[1]:
        return None
    return round((after[0] - before[0]) / (after[1] - before[1]), 3)


def run_prism(scene, res, spp, threads, out):
    """One `prism render`; returns wall seconds of the whole process and its summary line."""
    cmd = [PRISM, 'render', scene_file(scene), '-o', out, '--spp', str(spp),
           '--threads', str(threads), '--seed', str(SEED), '--resolution', f'{res}x{res}']
    ticks = cpu_ticks()
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    steal = steal_share(ticks, cpu_ticks())
    if p.returncode:
        fail(f'failed: {shlex.join(cmd)}\n{p.stderr}')
    m = SUMMARY.search(p.stderr)
    if not m:
        fail(f'no summary line in the output of {shlex.join(cmd)}:\n{p.stderr}')
    samples = int(m.group(3))
    if m.group(5) or samples != res * res * spp:
        fail(f'prism took {samples} samples, expected {res * res * spp}: {m.group(0)}')
    return {'seconds_wall': round(wall, 4), 'steal': steal, 'seconds_render': float(m.group(6)),
            'msamples_per_s_reported': float(m.group(7)), 'mrays_per_s': float(m.group(8)),
            'summary': m.group(0)}


def run_harness(script, *args):
    """Run a harness script under the venv python; returns (its JSON line, wall seconds)."""
    cmd = [VENV_PYTHON, script] + [str(a) for a in args]
    ticks = cpu_ticks()
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=PEERS, capture_output=True, text=True)
    wall = time.perf_counter() - t
    steal = steal_share(ticks, cpu_ticks())
    if p.returncode:
        fail(f'failed: {shlex.join(cmd)}\n{p.stdout}\n{p.stderr}')
    r = json.loads([ln for ln in p.stdout.splitlines() if ln.startswith('{')][-1])
    r['steal'] = steal
    return r, wall


def run_mitsuba(scene, res, maxdepth, spp, threads, out):
    """One render_mitsuba.py run (its JSON line plus the wall seconds of the whole process)."""
    r, wall = run_harness('render_mitsuba.py', '--scene', scene, '--variant', MITSUBA_VARIANT,
                          '--spp', spp, '--res', res, '--maxdepth', maxdepth,
                          '--threads', threads, '--seed', SEED, '--out', out)
    r['seconds_wall'] = round(wall, 4)
    return r


def compare(image, scene):
    """compare.py against the reference: the lum_ratio and relmse of the JSON line."""
    c, _ = run_harness('compare.py', image, reference(scene))
    return {'lum_ratio': c['lum_ratio'], 'relmse': c['relmse']}


def keep_best(best, run, key, tmp, out):
    """Return the run with the smaller run[key]; move its image from tmp to out if it is new."""
    if best is None or run[key] < best[key]:
        os.replace(tmp, out)
        return run
    os.remove(tmp)
    return best


def bench_scene(scene, a):
    """Best-of-runs timings of prism and Mitsuba on one scene (runs interleaved) plus errors."""
    res, maxdepth = scene_settings(scene)
    img = os.path.join(OUT, 'img')
    prism_out, mitsuba_out = (os.path.join(img, f'{p}-{scene}.exr') for p in ('prism', 'mitsuba'))
    prism = mitsuba = None
    prism_runs, mitsuba_runs, prism_steal, mitsuba_steal = [], [], [], []
    for i in range(a.runs):  # interleaved, so both see the same machine load
        print(f'{scene}: run {i + 1}/{a.runs}', file=sys.stderr)
        r = run_prism(scene, res, a.spp, a.threads, prism_out + '.tmp.exr')
        prism_runs.append(r['seconds_wall'])
        prism_steal.append(r['steal'])
        prism = keep_best(prism, r, 'seconds_wall', prism_out + '.tmp.exr', prism_out)
        r = run_mitsuba(scene, res, maxdepth, a.spp, a.threads, mitsuba_out + '.tmp.exr')
        mitsuba_runs.append(r['seconds_render'])
        mitsuba_steal.append(r['steal'])
        mitsuba = keep_best(mitsuba, r, 'seconds_render', mitsuba_out + '.tmp.exr', mitsuba_out)
    prism['msamples_per_s'] = round(res * res * a.spp / prism['seconds_wall'] / 1e6, 4)
    prism.update(seconds_wall_runs=prism_runs, steal_runs=prism_steal, image=prism_out,
                 **compare(prism_out, scene))
    mitsuba.update(seconds_render_runs=mitsuba_runs, steal_runs=mitsuba_steal, image=mitsuba_out,
                   **compare(mitsuba_out, scene))
    return {'scene': scene, 'res': res, 'maxdepth': maxdepth, 'spp': a.spp,
            'threads': a.threads, 'ratio': prism['msamples_per_s'] / mitsuba['msamples_per_s'],
            'prism': prism, 'mitsuba': mitsuba}


def targets(rows):
    """[(target description, scene, passed, value)] for the speed and luminance targets."""
    checks = []
    for r in rows:
        lum = r['prism']['lum_ratio']
        checks.append((f'speed: prism/Mitsuba samples/s >= {SPEED_TARGET:g}', r['scene'],
                       r['ratio'] >= SPEED_TARGET, f'{r["ratio"]:.3f}'))
        checks.append((f'luminance: |prism lum/ref - 1| <= {LUM_TOLERANCE:.0%}', r['scene'],
                       abs(lum - 1) <= LUM_TOLERANCE, f'{lum:.4f}'))
    return checks


def fmt_runs(times):
    """'1.23, 1.31' for a list of seconds."""
    return ', '.join(f'{t:.2f}' for t in times)


def fmt_steal(shares):
    """'12, 30' (per cent) for a list of steal shares; '-' where unknown."""
    return ', '.join('-' if x is None else f'{100 * x:.0f}' for x in shares)


def report(rows, checks, a):
    """The markdown report: settings, main table, timing details, targets."""
    cpu = next((ln.split(':', 1)[1].strip() for ln in open('/proc/cpuinfo')
                if ln.startswith('model name')), 'unknown CPU')
    commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=REPO,
                            capture_output=True, text=True).stdout.strip() or 'unknown'
    settings = '; '.join(sorted({f'{r["res"]}x{r["res"]}, max {r["maxdepth"]} bounces'
                                 for r in rows}))
    lines = [
        f'# prism vs Mitsuba 3 {MITSUBA_VARIANT} ({datetime.datetime.now():%Y-%m-%d %H:%M})',
        '',
        f'Machine: {os.cpu_count()} CPUs, {cpu}. prism commit {commit} (working tree as built). '
        f'Command: `{shlex.join(["bench.py"] + sys.argv[1:])}`.',
        f'{settings}, {a.spp} spp, {a.threads} threads, '
        f'seed {SEED}, best of {a.runs} run(s). prism: wall clock of the whole process; '
        f'Mitsuba: `mi.render` call only (`seconds_render`). Reference: {PEERS}/refs '
        '(Mitsuba scalar_spectral, 4096 spp).',
        '',
        '| scene | prism whole-process s | prism Msamples/s | Mitsuba llvm Msamples/s | ratio '
        '| prism lum/ref | prism relMSE | Mitsuba lum/ref | Mitsuba relMSE |',
        '|---|---|---|---|---|---|---|---|---|',
    ]
    for r in rows:
        p, m = r['prism'], r['mitsuba']
        lines.append(f'| {r["scene"]} | {p["seconds_wall"]:.2f} | {p["msamples_per_s"]:.3f} '
                     f'| {m["msamples_per_s"]:.3f} | {r["ratio"]:.3f} | {p["lum_ratio"]:.4f} '
                     f'| {p["relmse"]:.2e} | {m["lum_ratio"]:.4f} | {m["relmse"]:.2e} |')
    lines += [
        '',
        'Timing details in seconds (best run; all runs in order in parentheses):',
        '',
        '| scene | prism wall (runs) | prism own render s | prism own Msamples/s '
        '| Mitsuba render (runs) | Mitsuba cold render | Mitsuba s total | Mitsuba process wall |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for r in rows:
        p, m = r['prism'], r['mitsuba']
        lines.append(f'| {r["scene"]} '
                     f'| {p["seconds_wall"]:.2f} ({fmt_runs(p["seconds_wall_runs"])}) '
                     f'| {p["seconds_render"]:.2f} | {p["msamples_per_s_reported"]:.3f} '
                     f'| {m["seconds_render"]:.2f} ({fmt_runs(m["seconds_render_runs"])}) '
                     f'| {m["seconds_render_cold"]:.2f} '
                     f'| {m["seconds_total"]:.2f} | {m["seconds_wall"]:.2f} |')
    lines += [
        '',
        'CPU time taken by the hypervisor (steal, /proc/stat) during each run, per cent of '
        'the machine, runs in order; a run with much steal is slow for reasons of its own:',
        '',
        '| scene | prism runs | Mitsuba runs (whole harness process) |',
        '|---|---|---|',
    ]
    for r in rows:
        lines.append(f'| {r["scene"]} | {fmt_steal(r["prism"]["steal_runs"])} '
                     f'| {fmt_steal(r["mitsuba"]["steal_runs"])} |')
    lines += ['', 'Targets:', '']
    lines += [f'- {"PASS" if ok else "FAIL"} {scene}: {what} ({value})'
              for what, scene, ok, value in checks]
    return '\n'.join(lines) + '\n'


def main():
    scenes = available_scenes() if os.path.isdir(os.path.join(PEERS, 'scenes')) else []
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--scenes', nargs='+',
                   default=[s for s in ('cornell', 'cornell-glass', 'cornell-fog') if s in scenes],
                   choices=scenes or None)
    p.add_argument('--runs', type=int, default=3, help='best of N runs (default 3)')
    p.add_argument('--spp', type=int, default=64)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--no-build', action='store_true', help='use the existing target/release/prism')
    p.add_argument('--strict', action='store_true', help='exit 1 if a target fails')
    a = p.parse_args()
    if a.runs < 1:
        p.error('--runs must be >= 1')
    check_environment()
    if not a.no_build:
        build()
    if not os.access(PRISM, os.X_OK):
        fail(f'{PRISM} not found (run without --no-build)')
    os.makedirs(os.path.join(OUT, 'img'), exist_ok=True)
    rows = [bench_scene(s, a) for s in a.scenes]
    checks = targets(rows)
    md = report(rows, checks, a)
    stem = os.path.join(OUT, f'results-{datetime.date.today().isoformat()}')
    with open(stem + '.md', 'w') as f:
        f.write(md)
    with open(stem + '.json', 'w') as f:
        json.dump(rows, f, indent=1)
    print(md)
    print(f'wrote {stem}.md and {stem}.json')
    if a.strict and not all(ok for _, _, ok, _ in checks):
        sys.exit(1)


if __name__ == '__main__':
    main()
