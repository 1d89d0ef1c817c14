#!/usr/bin/env python3
# Interim check of a run against the converged reference while the latter is
# incomplete: for every point both hold, the means over the trials both have
# (same trial index, hence the same seed) and the deviation in standard
# errors of the converged mean over those trials. `physrc compare` needs the
# finished summary.csv; this reads the trial logs. Usage:
#   python3 docs/convergence/paired-interim.py docs/convergence/trials.jsonl RUN/trials.jsonl
import json, math, collections, sys
def load(f):
    d={}
    for l in open(f):
        r=json.loads(l)
        if r['status']!='ok': continue
        m={}
        for t in r['targets']:
            m['nmse:'+t['name']]=t['readout']['nmse_paper']
        for c in r['capacities']:
            for i,v in enumerate(c['capacity']):
                m[f'C{i+1}']=v
        d[(r['point_label'],r['trial'])]=m
    return d
conv=load(sys.argv[1]); dflt=load(sys.argv[2])
pts=collections.defaultdict(list)
for k in conv:
    if k in dflt: pts[k[0]].append(k)
zs=[]
for p,keys in pts.items():
    n=len(keys)
    if n<3: continue
    for m in conv[keys[0]]:
        a=[conv[k][m] for k in keys]; b=[dflt[k][m] for k in keys]
        ma=sum(a)/n; mb=sum(b)/n
        sd=math.sqrt(sum((x-ma)**2 for x in a)/(n-1))
        se=sd/math.sqrt(n)
        if se==0:
            z=0 if ma==mb else float('inf')
        else: z=(mb-ma)/se
        zs.append((abs(z),p,m,n,ma,mb))
zs.sort(reverse=True)
print(len(pts),'points', len(zs),'values; rms',math.sqrt(sum(z[0]**2 for z in zs if math.isfinite(z[0]))/len(zs)))
for z in zs[:15]: print('%.2f %s %s n=%d conv=%.4g def=%.4g'%z)
print('over 1:',sum(1 for z in zs if z[0]>1))
