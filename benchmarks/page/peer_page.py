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
sections['DIRTY'] = ' (with uncommitted changes)' if d['git'].get('dirty') else ''
sections['LOAD'] = f"{m['load_average_at_start'][0]:.2f} / {m['load_average_at_end'][0]:.2f}"
total = sum(sc.get('total_time_s', 0.0) for sc in d['scenes'].values())
sections['DURATION'] = f"about {total / 60:.0f} min of sweeps on this machine (--quick: about 30 s)"
pend_runs = [r for k in ('thin', 'thick') if k in d['scenes'] for r in d['scenes'][k]['runs']]
sections['STEPS'] = ', '.join(f"{1e3 * h:g}" for h in sorted({r['h'] for r in pend_runs})) + ' ms'
res = [f"{r['element']} n={r['elements']}, h {1e3 * r['h']:g} ms" for r in pend_runs
       if r['code'] == 'exudyn' and r.get('resampled')]
res = sorted(set(res))
sections['RESAMPLED'] = ('runs resampled: ' + '; '.join(res)) if res else 'no run needed it'


def rec(scene, y, thr):
    return next(r for r in d['scenes'][scene]['equal_accuracy'] if r['yardstick'] == y and r['threshold'] == thr)
def val(scene, thr, kind, y='own'):
    v = rec(scene, y, thr)['ratios'][kind]
    return v['ratio'] if v and v['ratio'] is not None else None
def rt(scene, thr, kind, y='own'):
    v = val(scene, thr, kind, y)
    return f"{v:.2f}x" if v is not None else 'n/r'
def tolv(scene, kind):
    return [x['ratio'] for x in d['scenes'][scene]['tolerances'] if x['exudyn_element'] == kind]
def who(scene, thr, kind=None, y='own'):
    r = rec(scene, y, thr)
    return f"`{r['ours']}`" if kind is None else f"`{r['ratios'][kind]['exudyn']}`"
def met(v):
    return 'met' if v is not None and v <= 1.0 else '**not met**'
def speed(v):
    """'1.8x faster' / '2.3x slower' (ratio = our time / Exudyn's)."""
    if v is None:
        return 'not comparable (n/r)'
    return f"{1 / v:.1f}x faster" if v < 1 else f"{v:.1f}x slower"
def arrow(vals):
    return ' -> '.join(f"{v:.2f}x" for v in vals)
def trend(vals):
    if len(vals) < 2:
        return ''
    return ("Exudyn's modified Newton gains more than ours" if vals[-1] > vals[0]
            else "ours gains more than Exudyn's")

t1, t01 = val('thin', 0.01, 'ge3d'), val('thin', 0.001, 'ge3d')
k1, k01 = val('thick', 0.01, 'ge3d'), val('thick', 0.001, 'ge3d')
c1, c01 = val('cantilever', 0.01, 'ge3d'), val('cantilever', 0.001, 'ge3d')
tt, tk = tolv('thin', 'ge3d'), tolv('thick', 'ge3d')
planar = [v for v in (val('thin', 0.01, 'ge2d'), val('thin', 0.001, 'ge2d'),
                      val('thick', 0.01, 'ge2d'), val('thick', 0.001, 'ge2d')) if v is not None]
meaning = f"""The ratio is *our time / Exudyn's time* at the same error against each
code's own converged solution (the `own` rows); below 1 we are faster.

* **Thin pendulum against the 3D geometrically exact beam (the issue's
  target: at most 1.0x).**  At 1 % our cheapest run ({who('thin', 0.01)})
  takes {rt('thin', 0.01, 'ge3d')} the time of Exudyn's cheapest `ge3d` run
  ({who('thin', 0.01, 'ge3d')}): target {met(t1)}.  At 0.1 % the ratio is
  {rt('thin', 0.001, 'ge3d')} ({who('thin', 0.001)} against
  {who('thin', 0.001, 'ge3d')}): {met(t01)}.  The same 1 % pair, rerun once
  at the default tolerances (first row of the tolerance table), gives
  {f"{tt[0]:.2f}x" if tt else 'n/a'}.
* **Thick pendulum against `ge3d`:** {rt('thick', 0.01, 'ge3d')} at 1 % and
  {rt('thick', 0.001, 'ge3d')} at 0.1 % ({met(k1)} / {met(k01)}).
* **Against Exudyn's planar beam `ge2d`**: thin {rt('thin', 0.01, 'ge2d')}
  (1 %) and {rt('thin', 0.001, 'ge2d')} (0.1 %), thick
  {rt('thick', 0.01, 'ge2d')} and {rt('thick', 0.001, 'ge2d')}{
  f": we are {min(planar):.1f}-{max(planar):.1f}x slower" if planar and min(planar) > 1 else ""}.  With
  3 coordinates per node and a resultant section law it costs a small
  fraction of Exudyn's own 3D beam at the same n (compare the `ge2d` and
  `ge3d` rows); ours is a 3D continuum beam.  The cables: thin, 1 %,
  `cable3d` {rt('thin', 0.01, 'cable3d')} and `cable2d`
  {rt('thin', 0.01, 'cable2d')}; being Euler-Bernoulli beams (no shear, no
  rotary inertia) they miss the thresholds wherever their columns show
  `n/r`.
* **Large cantilever:** against `ge3d` {rt('cantilever', 0.01, 'ge3d')}
  (1 %, {speed(c1)}) and {rt('cantilever', 0.001, 'ge3d')} (0.1 %,
  {speed(c01)}); against `ge2d` {rt('cantilever', 0.01, 'ge2d')} and
  {rt('cantilever', 0.001, 'ge2d')}.  A static solve is a handful of
  Newton iterations in both codes; ours factorises the banded tangent of
  the continuum element (12 coordinates per node) in each of them.
* **Newton tolerances.**  Loosening both codes' tolerances by 100x and
  10^4x changes the histories by far less than the thresholds (the
  `change` columns); the ratio against `ge3d` goes thin {arrow(tt)}, thick
  {arrow(tk)}: on the thin pendulum {trend(tt)}.  The target is judged
  at the default tolerances, as each code ships.
* **Across codes.**  The cross rows compare both codes with one
  reference.  In the thin pendulum our ECM and Exudyn converge to the same
  history, and the `exudyn` rows give {rt('thin', 0.01, 'ge3d', 'exudyn')}
  (1 %) and {rt('thin', 0.001, 'ge3d', 'exudyn')} (0.1 %) against `ge3d`.
  Where the models differ by more than the threshold (GCM with nu = 0.3;
  the thick pendulum's large strains; the cantilever's Poisson and shear
  effects) a code cannot reach the other's reference, and a run that does
  lands there by a cancelling discretisation error.

In short: against Exudyn's 3D geometrically exact beam we are
{speed(t1)} on the thin pendulum at 1 % and {speed(t01)} at 0.1 %,
{speed(k1)} / {speed(k01)} on the thick pendulum and {speed(c1)} /
{speed(c01)} on the static cantilever; against Exudyn's planar elements,
which solve the same planar motions with a fraction of the unknowns, see
the `ge2d` and cable columns."""
sections['MEANING'] = meaning
for k, v in sections.items():
    t = t.replace('{{' + k + '}}', v)
assert '{{' not in t, re.findall(r'\{\{\w+\}\}', t)
open(_args.out, 'w').write(t)
