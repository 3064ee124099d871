#!/usr/bin/env python3
"""Table of scripts/run-ablation.sh OUT [OUT_10]: success % / traj time s / e_dev_core m (E4) per cell;
variants missing a cell in OUT are taken from OUT_10 (a first 10-trial run: E3 at 1.5 m/s only)."""
import json,os
import sys
R30=sys.argv[1]; R10=sys.argv[2] if len(sys.argv) > 2 else ''
configs="paper paper+ego vcore -drop_core_term -drop_core_term_on_limits -core_path_guides -conflict_stops -slow_core_after_unresolved -restore_core_speed -varied_retries -escapes -detours -budget_growth -topologies -close_gap_sigma -alas_at_core -round_obstacle_ends".split()
cells30=[('e3-forest-1.0','E3 1.0'),('e3-forest-1.5','E3 1.5'),('e3-forest-2.0','E3 2.0'),('e4-wall-8','E4 8 m'),('e4-wall-10','E4 10 m'),('e4-wall-12','E4 12 m'),('e5-wall-17','E5'),('e6-indoor-wall','E6')]
map10={'e3-forest-1.5':'e3-forest'}
keys=['core_term_dropped','core_term_dropped_limits','core_path_guides','conflict_stops','unresolved_searches','core_speed_restores','core_roundings','varied_retries','escapes','detours','grown_budgets','other_topologies']
def cell(p,f):
    s=json.load(open(p))['summary']
    c=f"{100*s['success_rate']:.0f}"
    if s['traj_time'] is not None: c+=f" / {s['traj_time']:.1f}"
    if f.startswith('e4') and s['e_dev_core'] is not None: c+=f" / {s['e_dev_core']:.2f}"
    return c, s['counters']
print('| variant | trials | '+' | '.join(c[1] for c in cells30)+' | fired (sum over the row) |')
print('|---|---|'+'---|'*len(cells30)+'---|')
for c in configs:
    full=all(os.path.exists(f'{R30}/{c}/{f}/results.json') for f,_ in cells30)
    row=[]; fired={}
    for f,_ in cells30:
        if full: p=f'{R30}/{c}/{f}/results.json'
        else:
            g=map10.get(f,f); p=f'{R10}/{c}/{g}/results.json'
            if f.startswith('e3') and f!='e3-forest-1.5': row.append('–'); continue
        if not os.path.exists(p): row.append('–'); continue
        t,cn=cell(p,f); row.append(t)
        for k,v in cn.items(): fired[k]=fired.get(k,0)+v
    name=c if not c.startswith('-') else 'without '+c[1:]
    src=f'{R30}/{c}' if full else f'{R10}/{c}'
    first=f'{src}/e4-wall-8/results.json'
    n=str(json.load(open(first))['trials']) if os.path.exists(first) else '–'
    print(f'| {name} | {n} | '+' | '.join(row)+' | '+', '.join(f'{k} {fired.get(k,0)}' for k in keys if fired.get(k,0))+' |')
