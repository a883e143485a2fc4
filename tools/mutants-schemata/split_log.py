#!/usr/bin/env python3
"""Per-file survivor lists from a schemata run's log (or its outcomes.json when done)."""
import json, os, re, sys, collections
run = sys.argv[1]
out = os.path.join(run, "by_file"); os.makedirs(out, exist_ok=True)
res = {}
oj = os.path.join(run, "outcomes.json")
if os.path.exists(oj):
    d = json.load(open(oj))
    res = {n: r[0] for n, r in d["results"].items()}
    for n in d["fallback"]:
        res[n] = "fallback"
else:
    for l in open(run + ".log"):
        m = re.match(r"\s+\[\d+/\d+ \d+ s\] (\w+) [\d.]+ s (.*)$", l)
        if m:
            res[m.group(2)] = m.group(1)
by = collections.defaultdict(lambda: collections.defaultdict(list))
for n, r in res.items():
    by[n.split(":")[0]][r].append(n)
for f, g in sorted(by.items()):
    for r, ns in g.items():
        if r != "caught":
            open(os.path.join(out, f.replace("/", "_") + "." + r + ".txt"), "w").write("".join(x + "\n" for x in sorted(ns)))
    print(f, {r: len(ns) for r, ns in g.items()})
