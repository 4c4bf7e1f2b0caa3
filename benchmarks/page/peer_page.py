"""Assemble docs/peer.md from the template and one run of benchmarks.exudyn_peer (no number typed by hand).

    python -m benchmarks.exudyn_peer --json peer.json > peer.md
    python -m benchmarks.page.peer_page peer.md peer.json [--out docs/peer.md]
"""
import argparse
import json
import re
from pathlib import Path

_ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
_ap.add_argument("markdown", help="the printed output of benchmarks.exudyn_peer")
_ap.add_argument("json", help="its --json file")
_ap.add_argument("--out", default="docs/peer.md")
_args = _ap.parse_args()
lines = open(_args.markdown).read().split('\n')
d = json.load(open(_args.json))
t = (Path(__file__).resolve().parent / 'peer_template.md').read_text()

def block(start_pred, stop_pred=lambda l: l == '' , skip_heading=True, from_line=0):
    """lines from the first line matching start_pred (from from_line) up to the blank line ending its table."""
    i = next(k for k in range(from_line, len(lines)) if start_pred(lines[k]))
    out, k, seen_table = [], i, False
    while k < len(lines):
        l = lines[k]
        if l.startswith('|'):
            seen_table = True
        elif seen_table and l == '':
            break
        out.append(l)
        k += 1
    return '\n'.join(out).strip('\n'), k

def fence(text):
    return "```text\n" + text + "\n```"

def para(prefix):
    return fence(next(l for l in lines if l.startswith(prefix)))

sections = {}
for key, title in [('THIN', 'thin pendulum'), ('THICK', 'thick pendulum'), ('CANT', 'large cantilever')]:
    head = next(l for l in lines if l.startswith(title + ',') or l.startswith(title + ' ('))
    sections[key + '_HEAD'] = fence(head)
    runs, _ = block(lambda l, t=title: l == f'### {t}')
    sections[key + '_RUNS'] = runs.replace(f'### {title}\n\n', '')
    ratio, _ = block(lambda l, t=title: l.startswith(f'{t}: time ours / Exudyn'))
    sections[key + '_RATIO'] = ratio
    if key != 'CANT':
        tol, _ = block(lambda l, t=title: l.startswith(f"{t}: the 'own, 1 %' pairs"))
        sections[key + '_TOL'] = tol
sections['CHECK'], _ = block(lambda l: l.startswith('modelling check:'))
m = d['machine']
sections['MACHINE'] = (f"{m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, "
                       f"scipy {m['scipy']}, scikit-fem {m['scikit-fem']}")
sections['EXUDYN'] = d['exudyn_version']
sections['COMMIT'] = d['git']['commit'][:7]
sections['COMMAND_LINE'] = f"`{d['command']}`"

def rec(scene, y, thr):
    return next(r for r in d['scenes'][scene]['equal_accuracy'] if r['yardstick'] == y and r['threshold'] == thr)
def rt(scene, thr, kind, y='own'):
    v = rec(scene, y, thr)['ratios'][kind]
    return f"{v['ratio']:.2f}x" if v and v['ratio'] is not None else 'n/r'
def tol(scene, kind):
    return [f"{x['ratio']:.2f}x" for x in d['scenes'][scene]['tolerances'] if x['exudyn_element'] == kind]
def who(scene, thr, kind=None, y='own'):
    r = rec(scene, y, thr)
    return f"`{r['ours']}`" if kind is None else f"`{r['ratios'][kind]['exudyn']}`"

tt, tk = tol('thin', 'ge3d'), tol('thick', 'ge3d')
meaning = f"""The ratio is *our time / Exudyn's time* at the same error against each
code's own converged solution (the `own` rows); below 1 we are faster.

* **Thin pendulum against the 3D geometrically exact beam (the issue's
  target: at most 1.0x).**  At 1 % our cheapest run ({who('thin', 0.01)})
  takes {rt('thin', 0.01, 'ge3d')} the time of Exudyn's cheapest `ge3d` run
  ({who('thin', 0.01, 'ge3d')}): the target is **not met** at 1 %, we are
  slightly slower.  At 0.1 % the ratio is {rt('thin', 0.001, 'ge3d')}
  ({who('thin', 0.001)} against {who('thin', 0.001, 'ge3d')}): met.  The
  cubic ANCF24 needs fewer elements than the linear (two-node) rod as the
  accuracy tightens, so the ratio falls with the threshold.  The same
  pairs, rerun once each at the default tolerances (first rows of the
  tolerance table), give {tt[0]}: close to parity, and above it in both
  measurements.
* **Thick pendulum against `ge3d`:** {rt('thick', 0.01, 'ge3d')} at 1 % and
  {rt('thick', 0.001, 'ge3d')} at 0.1 %: met at both.  Here Exudyn's rod
  converges slowly (many elements for the same error) while five ANCF24
  elements already reach 1 %.
* **Against Exudyn's planar beam `ge2d`** we are far slower: thin
  {rt('thin', 0.01, 'ge2d')} (1 %) and {rt('thin', 0.001, 'ge2d')} (0.1 %),
  thick {rt('thick', 0.01, 'ge2d')} and {rt('thick', 0.001, 'ge2d')}.  With
  3 coordinates per node and a resultant section law it costs a small
  fraction of Exudyn's own 3D beam at the same n (compare the `ge2d` and
  `ge3d` rows); ours is a 3D continuum beam.  The
  cables are cheaper still where they are accurate enough (thin, 1 %:
  `cable3d` {rt('thin', 0.01, 'cable3d')}, `cable2d`
  {rt('thin', 0.01, 'cable2d')}); being Euler-Bernoulli beams they never
  reach 0.1 % of `ge3d` in the thick pendulum (`n/r`).
* **Large cantilever:** {rt('cantilever', 0.01, 'ge3d')} (1 %) and
  {rt('cantilever', 0.001, 'ge3d')} (0.1 %) against `ge3d`,
  {rt('cantilever', 0.01, 'ge2d')} and {rt('cantilever', 0.001, 'ge2d')}
  against `ge2d`: a static solve is a handful of Newton iterations in
  both codes, and one of ours (mostly the tangent of the continuum
  element, see `docs/performance.md`) costs several of Exudyn's.
* **Newton tolerances.**  Loosening both codes' tolerances by 100x and
  10^4x changes the histories by far less than the thresholds and speeds
  both up, Exudyn's modified Newton more than ours: thin against `ge3d`
  {' -> '.join(tt)}, thick {' -> '.join(tk)}.  The default tolerances
  are therefore the favourable setting for us; the target is judged
  there, as each code ships.
* **Across codes.**  The cross rows compare both codes with one
  reference.  In the thin pendulum our ECM and Exudyn converge to the same
  history, and the `ours-ecm` / `exudyn` rows give the same picture as
  `own` ({rt('thin', 0.01, 'ge3d', 'exudyn')} and
  {rt('thin', 0.001, 'ge3d', 'exudyn')} against `ge3d`).  Where the models
  differ by more than the threshold (GCM with nu = 0.3; the thick
  pendulum's large strains; the cantilever's Poisson and shear effects) a
  code cannot reach the other's reference, and a run that does lands
  there by a cancelling discretisation error.

In short: against Exudyn's 3D geometrically exact beam we are at parity on
the thin pendulum at 1 % (target missed by the margin above), faster at
0.1 % and on the thick pendulum, and several times slower on the static
cantilever; against Exudyn's planar elements, which solve the same planar
motions with a fraction of the unknowns, we are several to tens of times
slower (the `ge2d` and cable columns)."""
sections['MEANING'] = meaning
for k, v in sections.items():
    t = t.replace('{{' + k + '}}', v)
assert '{{' not in t, re.findall(r'\{\{\w+\}\}', t)
open(_args.out, 'w').write(t)
