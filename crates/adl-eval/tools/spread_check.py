#!/usr/bin/env python3
"""Standardised per-skill offsets on a figure's oracle tables: e_s / sd_s, where e_s is the skill's
ML logit offset of the measured rates from the model's predictions and sd_s the RMS of the
model's spreads on those pairs. If the spread is right, the z's follow the spread's own shape
(a Student t with the model's dof, or a normal): the share beyond 2 and 3 and the robust spread
are printed beside what that shape expects. Use the rates of `figure --oracle-screen 0` (the
screen records 0 or 1 for a stopped pair, which inflates offsets).
Usage: spread_check.py trace.json [model_dir (default models/precond)]"""
import json, sys, math
tr=json.load(open(sys.argv[1]))
model=sys.argv[2] if len(sys.argv)>2 else 'models/precond'
dof=json.load(open(model+'/config.json')).get('spread',{}).get('dof')
def tail(x):
    """P(|U| > x) for the spread's shape (numerical integration of the density)."""
    if dof is None:
        return math.erfc(x/math.sqrt(2))
    v=dof
    c=math.exp(math.lgamma((v+1)/2)-math.lgamma(v/2))/math.sqrt(v*math.pi)
    h=1e-3; n=int(x/h)
    inside=sum(c*(1+((i+0.5)*h)**2/v)**(-(v+1)/2)*h for i in range(n))
    return 1-2*inside
def median_abs():
    lo,hi=0.0,50.0
    for _ in range(60):
        mid=(lo+hi)/2
        if tail(mid)>0.5: lo=mid
        else: hi=mid
    return lo
seqs=tr['sequences'] if isinstance(tr,dict) and 'sequences' in tr else tr
def logit(p):
    p=min(max(p,1e-4),1-1e-4); return math.log(p/(1-p))
def sig(z): return 1/(1+math.exp(-z))
def offset(pairs):
    d=0.0
    for _ in range(60):
        g=c=0.0
        for z,r in pairs:
            q=sig(z+d); g+=r-q; c+=q*(1-q)
        st=g/max(c,1e-12); d=max(-10,min(10,d+st))
        if abs(st)<1e-9: break
    return d
rows={'pool':[], 'learned (known)':[], 'learned (plan)':[]}
for s in seqs:
    n=len(s['tasks'])
    mp=s.get('measured_pool'); mt=s.get('measured_transfer'); sp=s.get('model_spread')
    if mp is None or sp is None: continue
    for p,row in enumerate(s['model_pool']):
        pairs=[(logit(row[i]),mp[p][i]) for i in range(n)]
        sds=[sp['pre'][p][i] for i in range(n)]
        rows['pool'].append((offset(pairs), math.sqrt(sum(x*x for x in sds)/n)))
    known=s.get('model_transfer_known'); ksd=s.get('model_transfer_known_sd')
    for j in range(n):
        idx=[i for i in range(n) if mt[j][i] is not None]
        if len(idx)<3: continue
        pairs=[(logit(s['model_transfer'][j][i]),mt[j][i]) for i in idx]
        sds=[sp['transfer'][j][i] for i in idx]
        rows['learned (plan)'].append((offset(pairs), math.sqrt(sum(x*x for x in sds)/len(idx))))
        if known and known[j][idx[0]] is not None and ksd:
            pairs=[(logit(known[j][i]),mt[j][i]) for i in idx]
            sds=[ksd[j][i] for i in idx]
            rows['learned (known)'].append((offset(pairs), math.sqrt(sum(x*x for x in sds)/len(idx))))
def corr(a,b):
    ma=sum(a)/len(a); mb=sum(b)/len(b)
    sa=math.sqrt(sum((x-ma)**2 for x in a)); sb=math.sqrt(sum((x-mb)**2 for x in b))
    return sum((x-ma)*(y-mb) for x,y in zip(a,b))/(sa*sb)
print('expected under the spread (%s): z MAD-sd %.2f  |z|>2 %.1f%%  |z|>3 %.1f%%' % (
    'normal' if dof is None else 't, dof %g' % dof, 1.4826*median_abs(), 100*tail(2), 100*tail(3)))
for k,v in rows.items():
    if not v: continue
    z=[e/s for e,s in v if s>0]
    az=sorted(abs(x) for x in z); mad=1.4826*az[len(az)//2]
    sd=math.sqrt(sum(x*x for x in z)/len(z))
    e=sorted(abs(a) for a,_ in v)
    print('%-16s skills %4d  |e| MAD-sd %.2f  mean sd %.2f  z: MAD-sd %.2f  rms %.2f  |z|>2 %.1f%% |z|>3 %.1f%%  corr(|e|,sd) %.2f'%(
        k,len(v),1.4826*e[len(e)//2], sum(s for _,s in v)/len(v), mad, sd, 100*sum(x>2 for x in az)/len(az), 100*sum(x>3 for x in az)/len(az),
        corr([abs(a) for a,_ in v],[s for _,s in v])))
