"""How far the precondition model is off per skill, and how heavy the tail is.

The re-plan's prior on a skill's logit offset (`skill_offset_sd` in a model's metrics.json) is
1.4826 x the median |per-skill maximum-likelihood offset| on the validation skills. This tool
measures the same spread on other pairs, four ways:
  A. that estimator (per-skill ML offset, clamped at +-4, 1.4826 x median |d|);
  B. the same on skills with at least 5, 10, 20 pairs (few pairs inflate it);
  C. a random-effects fit: d ~ N(0, tau^2) integrated out on a grid, tau by maximum marginal
     likelihood with a profile 95 % interval (each offset's own estimation noise taken out);
  D. heavy tails: d ~ Student-t(nu, scale) by marginal likelihood, and the nonparametric
     maximum-likelihood prior (EM over the grid): its sd and its mass beyond |1.7| logits.
Plus the calibration (Brier against rates, ECE in 10 bins) of the same pairs.

Usage (numpy; the `adl` package for `pairs` and `heldout`):
  skill_offsets.py trace out/figure/trace.json [ROLLOUTS]
      the oracle's tables of a figure (run it with --oracle-screen 0 so every pair holds
      ROLLOUTS (default 20) rollouts; a screened pair holds the 0 or 1 of its screen); with a
      skill-aware model also the learned skills as predicted once known
  skill_offsets.py pairs out/gen-data/pairs.csv models/precond
      a data set's pairs against a model
  skill_offsets.py selftest
      the estimators on synthetic offsets of known spread (normal and Student-t)
  skill_offsets.py heldout out/gen-data target/debug/adl [skills|both]
      5 folds over the data set's skills (and with `both` its test tasks too, the figure's
      situation: neither task seen in training), each trained with `adl train --pairs` into a
      temporary directory, every held-out pair predicted by its fold's model
"""
import csv, json, math, os, random, subprocess, sys, tempfile
import numpy as np

GRID = np.linspace(-8, 8, 641)
DX = GRID[1] - GRID[0]

def logit(p):
    p = np.clip(p, 1e-4, 1 - 1e-4); return np.log(p / (1 - p))

def skill_loglik_on_grid(z, k, n):
    # log L(d) for d on GRID: sum over pairs of binomial log-likelihood (constant dropped)
    q = 1 / (1 + np.exp(-(z[:, None] + GRID[None, :])))
    q = np.clip(q, 1e-12, 1 - 1e-12)
    return (k[:, None] * np.log(q) + (n - k)[:, None] * np.log(1 - q)).sum(0)

def ml_offset(z, k, n):
    d = 0.0
    r = k / n
    for _ in range(50):
        q = 1 / (1 + np.exp(-(z + d))); grad = (n * (r - q)).sum(); curv = (n * q * (1 - q)).sum()
        step = grad / max(curv, 1e-12); d = float(np.clip(d + step, -4, 4))
        if abs(step) < 1e-9 or abs(d) == 4: break
    return d

def mad_sd(ds):
    return 1.4826 * float(np.median(np.abs(ds))) if len(ds) else float('nan')

def analyse(groups, label):
    keys = sorted(groups)
    ds = np.array([ml_offset(*groups[g]) for g in keys])
    npairs = np.array([len(groups[g][0]) for g in keys])
    print(f"## {label}: {len(keys)} skills, {npairs.sum()} pairs, pairs per skill median {int(np.median(npairs))} (min {npairs.min()}, max {npairs.max()})")
    print(f"A  committed estimator (1.4826 x median |ML offset|): {mad_sd(ds):.3f}; clamped at +-4: {int((np.abs(ds) == 4).sum())}")
    for m in (5, 10, 20):
        sel = npairs >= m
        if sel.sum() >= 2:
            print(f"B  skills with >= {m:2d} pairs ({sel.sum():4d} skills): {mad_sd(ds[sel]):.3f}")
    L = np.array([skill_loglik_on_grid(*groups[g]) for g in keys])  # skills x grid
    Lmax = L.max(1, keepdims=True); like = np.exp(L - Lmax)
    def marg(density):
        w = density * DX
        return float((np.log(like @ w + 1e-300) + Lmax[:, 0]).sum())
    taus = np.linspace(0.02, 2.5, 250)
    ll = [marg(np.exp(-GRID**2 / (2 * t * t)) / (t * math.sqrt(2 * math.pi))) for t in taus]
    ti = int(np.argmax(ll)); tau = taus[ti]
    # profile-likelihood 95 % interval (drop of 1.92)
    inside = taus[np.array(ll) >= ll[ti] - 1.92]
    print(f"C  random effects, normal: tau = {tau:.3f} [{inside.min():.3f}, {inside.max():.3f}] (log-lik {ll[ti]:.1f})")
    best = None
    for nu in (1, 2, 3, 5, 10, 30):
        for s in np.linspace(0.02, 2.5, 125):
            dens = np.exp(math.lgamma((nu + 1) / 2) - math.lgamma(nu / 2)) / (math.sqrt(nu * math.pi) * s) * (1 + (GRID / s)**2 / nu) ** (-(nu + 1) / 2)
            v = marg(dens)
            if best is None or v > best[0]: best = (v, nu, s)
    print(f"D  random effects, Student-t: nu = {best[1]}, scale = {best[2]:.3f} (log-lik {best[0]:.1f}; normal {ll[ti]:.1f})")
    w = np.ones(len(GRID)) / len(GRID) / DX
    for _ in range(500):
        post = like * w[None, :]; post /= post.sum(1, keepdims=True); w = post.mean(0) / DX
    sd = math.sqrt(float((w * DX * GRID**2).sum()))
    tail = float((w * DX)[np.abs(GRID) > 1.7].sum())
    print(f"D  nonparametric prior (NPMLE): sd {sd:.3f}, mass beyond |1.7|: {tail:.3f}, log-lik {marg(w):.1f}")
    # per-skill shrunk (posterior-mean) offsets under the normal fit, their spread
    dens = np.exp(-GRID**2 / (2 * tau * tau)); post = like * dens[None, :]; post /= post.sum(1, keepdims=True)
    pm = post @ GRID
    print(f"   posterior-mean offsets under the normal fit: sd {pm.std():.3f}; raw ML offsets: sd {ds.std():.3f}")
    return tau

def from_trace(path, rollouts, transfer_key='model_transfer'):
    t = json.load(open(path))
    pool, seq = {}, {}
    for s in t['sequences']:
        n = len(s['tasks'])
        if s.get('measured_pool'):
            for p, row in enumerate(s['measured_pool']):
                g = pool.setdefault(s['pool'][p], ([], [], []))
                for i, m in enumerate(row):
                    g[0].append(s['model_pool'][p][i]); g[1].append(m)
        if s.get('measured_transfer') and s.get(transfer_key):
            for j in range(n):
                for i in range(j + 1, n):
                    m = s['measured_transfer'][j][i]
                    g = seq.setdefault((s['sequence'], j), ([], [], []))
                    g[0].append(s[transfer_key][j][i]); g[1].append(m)
    def fin(groups):
        out = {}
        for key, (p, r, _) in groups.items():
            p = np.array(p); r = np.array(r, dtype=float)
            out[key] = (logit(p), np.round(r * rollouts), np.full(len(p), float(rollouts)))
        return out
    return fin(pool), fin(seq)

def calibration(groups, label):
    p = np.concatenate([1 / (1 + np.exp(-g[0])) for g in groups.values()])
    r = np.concatenate([g[1] / g[2] for g in groups.values()])
    bins = np.minimum((p * 10).astype(int), 9); ece = 0.0
    rows = []
    for b in range(10):
        sel = bins == b
        if sel.any():
            ece += sel.mean() * abs(p[sel].mean() - r[sel].mean())
            rows.append(f"{p[sel].mean():.2f}->{r[sel].mean():.2f} ({sel.sum()})")
    print(f"   {label}: Brier vs rates {np.mean((p - r)**2):.4f}, ECE {ece:.3f}: " + ", ".join(rows))


def groups_of(rows, probs):
    groups = {}
    for r, p in zip(rows, probs):
        g = groups.setdefault(r['train_task'], ([], [], []))
        g[0].append(p); g[1].append(float(r['successes'])); g[2].append(float(r['trials']))
    return {k: (logit(np.array(v[0])), np.array(v[1]), np.array(v[2])) for k, v in groups.items()}

def predict(model, rows):
    names = model.feature_names
    a = np.array([[float(r['train_' + f]) for f in names] for r in rows])
    b = np.array([[float(r['test_' + f]) for f in names] for r in rows])
    return np.asarray(model.predict(a, b))

def heldout(data, binary, mode):
    import adl
    rows = list(csv.DictReader(open(os.path.join(data, 'pairs.csv'))))
    features = json.load(open(os.path.join(data, 'manifest.json')))['feature_names']
    skills = sorted({r['train_task'] for r in rows}); random.Random(3).shuffle(skills)
    tests = sorted({r['test_task'] for r in rows}); random.Random(4).shuffle(tests)
    fields = list(rows[0].keys())
    held_rows, probs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(5):
            hs = set(skills[k::5]); ht = set(tests[k::5]) if mode == 'both' else set()
            train = os.path.join(tmp, f'fold{k}.csv')
            with open(train, 'w', newline='') as f:
                w = csv.DictWriter(f, fieldnames=fields); w.writeheader()
                w.writerows(r for r in rows if r['train_task'] not in hs and r['test_task'] not in ht)
            out = os.path.join(tmp, f'model{k}')
            subprocess.run([binary, 'train', '--pairs', train, '--features', ','.join(features),
                            '--out', out], check=True, capture_output=True)
            sel = [r for r in rows if r['train_task'] in hs and (mode != 'both' or r['test_task'] in ht)]
            held_rows += sel; probs += list(predict(adl.Predictor.load(out), sel))
    groups = groups_of(held_rows, probs)
    what = 'skills and test tasks' if mode == 'both' else 'skills'
    analyse(groups, f'{data}: {what} held out (5 folds)'); calibration(groups, 'calibration')

if __name__ == '__main__':
    mode = sys.argv[1] if len(sys.argv) > 1 else ''
    if mode == 'trace':
        rollouts = int(sys.argv[3]) if len(sys.argv) > 3 else 20
        pool, seq = from_trace(sys.argv[2], rollouts)
        analyse(seq, 'figure: learned skills on later tasks (j < i)'); calibration(seq, 'calibration')
        analyse(pool, 'figure: pool skills on sequence tasks'); calibration(pool, 'calibration')
        _, known = from_trace(sys.argv[2], rollouts, 'model_transfer_known')
        if known:
            analyse(known, 'figure: learned skills once known (a skill-aware model)')
            calibration(known, 'calibration')
    elif mode == 'pairs':
        import adl
        rows = list(csv.DictReader(open(sys.argv[2])))
        groups = groups_of(rows, predict(adl.Predictor.load(sys.argv[3]), rows))
        analyse(groups, f'{sys.argv[2]} against {sys.argv[3]}'); calibration(groups, 'calibration')
    elif mode == 'heldout':
        heldout(sys.argv[2], sys.argv[3], sys.argv[4] if len(sys.argv) > 4 else 'skills')
    elif mode == 'selftest':
        # known spreads: 200 skills x 10 pairs x 20 trials, offsets N(0, 0.8^2) and t(2, 0.4)
        rng = np.random.default_rng(1)
        for name, d in (('normal tau 0.8', rng.normal(0, 0.8, 200)),
                        ('Student-t nu 2 scale 0.4', 0.4 * rng.standard_t(2, 200))):
            groups = {}
            for k, dk in enumerate(d):
                z = logit(rng.uniform(0.05, 0.95, 10)); n = np.full(10, 20.0)
                groups[k] = (z, rng.binomial(20, 1 / (1 + np.exp(-(z + dk)))).astype(float), n)
            analyse(groups, f'synthetic, {name} (the drawn offsets: sd {d.std():.3f}, median |d| x 1.4826 {1.4826 * np.median(np.abs(d)):.3f})')
    else:
        sys.exit(__doc__)
