#!/usr/bin/env python3
"""Mutation testing by mutant schemata, over cargo-mutants' own mutant list.

cargo-mutants builds the crate once per mutant. This driver takes the same
mutants (`cargo mutants --list --json`, the same names), writes all of them
into the source at once, each behind `crate::__mutant_at(SITE) == ID` (the
process reads DRONESIM_MUTANT once; 0 = the original program), builds once,
runs every test once unmutated recording which mutation sites it reaches
(DRONESIM_MUTANT_TRACE), and then judges each mutant by the tests that reach
its site, fastest first, stopping at the first failure:

  caught     a reaching test failed
  timeout    a reaching test ran past max(20 s, 5 x its unmutated time + 10 s)
  missed     every reaching test passed
  unreached  no test reaches the site (missed, and said why)
  unjudged   SCHEMATA_BUDGET seconds of tests passed without a failure
             (count it as missed until judged with a larger budget)
  fallback   not in the schema: its code does not compile there. Blamed on
             its own replacement ("arm": the replacement does not type-check,
             which cargo-mutants reports as unviable) or on the whole site
             ("site", e.g. a const context): judge those with cargo-mutants.

Child processes (the CLI spawned by integration tests) inherit DRONESIM_MUTANT,
so they run the same mutant. Each test runs in its own process group, killed
as a group on timeout.

usage: schemata.py TREE OUTDIR FILE ...
  TREE   a clean git work tree of the crate (its files are rewritten in place
         and restored with `git checkout` at the end)
  OUTDIR results: caught/missed/... .txt, outcomes.json, progress.jsonl (one
         line per judged mutant as it comes; a rerun at the same HEAD resumes)
"""
import json, os, signal, subprocess, sys, time, re, concurrent.futures as cf

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "target/release/mutants-schemata")
ENV = "DRONESIM_MUTANT"
PROFILE = os.environ.get("SCHEMATA_PROFILE", "release")
ID_FN = '''
#[doc(hidden)]
/// Mutation-testing schema switch, written by the schemata driver into a
/// scratch tree only: returns the active mutant (DRONESIM_MUTANT, 0 = none)
/// and, with DRONESIM_MUTANT_TRACE=FILE, appends each site reached once.
pub fn __mutant_at(site: u32) -> u32 {
    use std::io::Write as _;
    static ID: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    #[allow(clippy::type_complexity)]
    static TRACE: std::sync::OnceLock<Option<std::sync::Mutex<(std::collections::HashSet<u32>, std::fs::File)>>> =
        std::sync::OnceLock::new();
    let t = TRACE.get_or_init(|| {
        let p = std::env::var_os("DRONESIM_MUTANT_TRACE")?;
        let f = std::fs::OpenOptions::new().create(true).append(true).open(p).ok()?;
        Some(std::sync::Mutex::new((std::collections::HashSet::new(), f)))
    });
    if let Some(t) = t {
        let mut g = t.lock().unwrap_or_else(|e| e.into_inner());
        if g.0.insert(site) {
            let _ = writeln!(g.1, "{site}");
        }
    }
    *ID.get_or_init(|| std::env::var("DRONESIM_MUTANT").ok().and_then(|s| s.parse().ok()).unwrap_or(0))
}
'''


def sh(cmd, cwd, **kw):
    return subprocess.run(cmd, cwd=cwd, text=True, capture_output=True, **kw)


def main():
    tree, outdir = sys.argv[1], sys.argv[2]
    specs = []
    for a in sys.argv[3:]:
        parts = a.split(":")
        f = parts[0]
        lib = parts[1] if len(parts) > 1 else "-"
        it = parts[2] if len(parts) > 2 else "-"
        specs.append((f, None if lib == "-" else lib, [] if it == "-" else it.split(",")))
    os.makedirs(outdir, exist_ok=True)
    st = sh(["git", "status", "--porcelain", "--untracked-files=no"], tree).stdout.strip()
    assert not st, f"tree not clean: {st}"
    head = sh(["git", "rev-parse", "HEAD"], tree).stdout.strip()
    mutants = {}  # id -> dict
    nid = 1
    for f, lib, it in specs:
        r = sh(["cargo", "mutants", "--list", "--json", "-f", f], tree)
        for m in json.loads(r.stdout):
            if m["file"] != f:
                continue
            m["id"] = nid
            m["lib"], m["it"] = lib, it
            mutants[nid] = m
            nid += 1
    print(f"{len(mutants)} mutants in {len(specs)} files at {head[:10]}", flush=True)
    excluded = set()
    only = os.environ.get("SCHEMATA_ONLY")
    if only:
        # Judge only these mutants (names, one a line, as in missed.txt); the rest stay out.
        names = {l.strip() for l in open(only) if l.strip()}
        excluded = {i for i, m in mutants.items() if m["name"] not in names}
        unknown = names - {m["name"] for m in mutants.values()}
        if unknown:
            print(f"  {len(unknown)} names in {only} not in the list (file changed?): {sorted(unknown)[:5]}")
        print(f"  SCHEMATA_ONLY: {len(mutants) - len(excluded)} mutants", flush=True)
    pre_excluded = set(excluded)
    why = {}  # fallback reason per mutant: arm (its own code fails to compile), site, unmatched
    t0 = time.time()
    try:
        for attempt in range(12):
            regions = write_schema(tree, specs, mutants, excluded, outdir)
            b = sh(["cargo", "test", "--profile", PROFILE, "--no-run", "--lib", "--test", "it",
                    "--message-format=json"], tree)
            errs, exes = [], {}
            for line in b.stdout.splitlines():
                try:
                    msg = json.loads(line)
                except ValueError:
                    continue
                if msg.get("reason") == "compiler-message" and msg["message"]["level"] == "error":
                    errs.append(msg["message"])
                if msg.get("reason") == "compiler-artifact" and msg.get("executable") and msg["profile"]["test"]:
                    kind = msg["target"]["kind"][0]
                    exes["lib" if kind == "lib" else msg["target"]["name"]] = msg["executable"]
            if b.returncode == 0:
                break
            arm_ids, site_ids = blame(errs, regions, tree)
            # A site that fails as a whole (a `let` binding breaking inference, a const context):
            # try once with duplicated operands; a mutant whose own arm fails is out.
            retry = {i for i in site_ids - arm_ids if not mutants[i].get("dup")}
            for i in retry:
                mutants[i]["dup"] = True
            new = arm_ids | (site_ids - retry)
            if not new and not retry:
                print(b.stderr[-4000:])
                raise SystemExit("compile failed with errors not blamed on a mutant")
            for i in new:
                why.setdefault(i, "arm" if i in arm_ids else "site")
            excluded |= new
            print(f"  build {attempt + 1}: {len(errs)} errors, {len(new)} mutants out, {len(retry)} retried duplicated "
                  f"({len(excluded)} in all, {time.time() - t0:.0f} s)", flush=True)
        else:
            raise SystemExit("schema did not converge")
        placed = [i for i in mutants if i not in excluded and i not in regions["unmatched"]]
        fallback = sorted(set(mutants) - set(placed) - pre_excluded)
        print(f"built in {time.time() - t0:.0f} s: {len(placed)} in the schema, {len(fallback)} fallback", flush=True)
        site_of(mutants, placed)
        results = run_all(tree, exes, mutants, placed, outdir)
    finally:
        sh(["git", "checkout", "--", "."], tree)
        assert not sh(["git", "status", "--porcelain", "--untracked-files=no"], tree).stdout.strip()
    for i in fallback:
        why.setdefault(i, "unmatched" if i in regions["unmatched"] else "site")
    write_outcomes(outdir, mutants, results, fallback, head, why)


def write_schema(tree, specs, mutants, excluded, outdir):
    allreg = {"by_file": {}, "unmatched": set()}
    for f, _, _ in specs:
        src = sh(["git", "show", f"HEAD:{f}"], tree).stdout
        pin = os.path.join(outdir, "orig_" + f.replace("/", "_"))
        open(pin, "w").write(src)
        ms = [{"id": m["id"], "genre": m["genre"], "span": m["span"], "replacement": m["replacement"],
               "dup": bool(m.get("dup"))}
              for m in mutants.values() if m["file"] == f and m["id"] not in excluded]
        mj = os.path.join(outdir, "m_" + f.replace("/", "_") + ".json")
        rj = os.path.join(outdir, "r_" + f.replace("/", "_") + ".json")
        json.dump(ms, open(mj, "w"))
        r = subprocess.run([TOOL, "rewrite", pin, mj, os.path.join(tree, f), rj], text=True, capture_output=True)
        if r.returncode != 0:
            raise SystemExit(f"rewrite {f}: {r.stderr}")
        rep = json.load(open(rj))
        allreg["by_file"][f] = rep["regions"]
        allreg["unmatched"] |= set(rep["unmatched"])
    lib = os.path.join(tree, "src/lib.rs")
    src = sh(["git", "show", "HEAD:src/lib.rs"], tree).stdout
    open(lib, "w").write(src + ID_FN)
    return allreg


def blame(errs, regions, tree):
    """(ids blamed through their own arm, ids blamed through their whole site)."""
    arm, site = set(), set()
    for e in errs:
        hit = False
        # Primary spans first; then the labels (a "value moved here" inside a mutant's arm).
        for sp in sorted(e["spans"], key=lambda s: not s["is_primary"]):
            if hit and not sp["is_primary"]:
                break
            # A span inside a macro expansion: walk to the call site in our file.
            s = sp
            while s is not None and s["file_name"] not in regions["by_file"] and s.get("expansion"):
                s = s["expansion"]["span"]
            if s is None or s["file_name"] not in regions["by_file"]:
                continue
            pos = (s["line_start"], s["column_start"])
            best = None
            for rg in regions["by_file"][s["file_name"]]:
                if tuple(rg["start"]) <= pos <= tuple(rg["end"]):
                    size = (rg["end"][0] - rg["start"][0], rg["end"][1] - rg["start"][1])
                    if best is None or size < best[0]:
                        best = (size, rg)
            if best:
                (arm if best[1]["arm"] else site).update(best[1]["ids"])
                hit = True
        if not hit:
            print("  unblamed:", e["rendered"][:1500], file=sys.stderr)
    return arm, site


def site_of(mutants, placed):
    """The site of each placed mutant: the first placed id at its position, as the rewriter numbers it."""
    first = {}
    for i in sorted(placed):
        m = mutants[i]
        k = (m["file"], m["genre"], m["span"]["start"]["line"], m["span"]["start"]["column"])
        if m["genre"] == "MatchArm":
            k = k + (i,)
        first.setdefault(k, i)
        m["site"] = first[k]


def list_tests(exe, tree):
    out = sh([exe, "--list", "--format", "terse"], tree).stdout.splitlines()
    ign = set(sh([exe, "--list", "--format", "terse", "--ignored"], tree).stdout.splitlines())
    return [l[: -len(": test")] for l in out if l.endswith(": test") and l not in ign]


def limit(name):
    """Caps a mutant's memory (a mutated loop that allocates without end) at
    SCHEMATA_MEM_GB (default 6) of data segment; the browser test (Chromium
    reserves tens of GB of address space) runs uncapped."""
    import resource
    gb = float(os.environ.get("SCHEMATA_MEM_GB", "6"))

    def f():
        if "browser" not in name:
            resource.setrlimit(resource.RLIMIT_DATA, (int(gb * 2**30), int(gb * 2**30)))
    return f


def run_test(tree, exe, name, env, timeout):
    t = time.time()
    # Its own process group: a timeout kills the test and every child it spawned (the CLI runs).
    p = subprocess.Popen([exe, "--exact", name, "--test-threads=1", "-q"], cwd=tree, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=limit(name),
                         start_new_session=True)
    try:
        rc = p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        return "timeout", time.time() - t
    finally:
        try:
            os.killpg(p.pid, signal.SIGKILL)  # stragglers of a finished test
        except ProcessLookupError:
            pass
    return ("pass" if rc == 0 else "fail"), time.time() - t


def trace_pass(tree, exes, outdir, jobs):
    """Every test once, unmutated, recording the sites it reaches and its time."""
    tests = [(k, n) for k in ("lib", "it") for n in list_tests(exes[k], tree)]
    tdir = os.path.join(outdir, "trace")
    os.makedirs(tdir, exist_ok=True)
    info = {}
    t0 = time.time()

    def one(kn):
        k, n = kn
        f = os.path.join(tdir, k + "__" + re.sub(r"[^A-Za-z0-9_]", "_", n))
        if os.path.exists(f):
            os.remove(f)
        env = dict(os.environ, DRONESIM_MUTANT_TRACE=f, CARGO_MANIFEST_DIR=tree)
        env.pop(ENV, None)
        res, dt = run_test(tree, exes[k], n, env, 1800)
        sites = set()
        if os.path.exists(f):
            sites = {int(x) for x in open(f).read().split()}
        return kn, res, dt, sites

    with cf.ThreadPoolExecutor(max_workers=jobs) as ex:
        for n, (kn, res, dt, sites) in enumerate(ex.map(one, tests), 1):
            info[kn] = (res, dt, sites)
            if res != "pass":
                print(f"  baseline {res}: {kn} (left out)", flush=True)
            if n % 50 == 0:
                print(f"  trace {n}/{len(tests)} {time.time() - t0:.0f} s", flush=True)
    json.dump({f"{k}::{n}": [r, dt, sorted(s)] for (k, n), (r, dt, s) in info.items()},
              open(os.path.join(outdir, "trace.json"), "w"))
    print(f"trace pass: {len(tests)} tests in {time.time() - t0:.0f} s wall, "
          f"{sum(v[1] for v in info.values()):.0f} s test time", flush=True)
    return {kn: v for kn, v in info.items() if v[0] == "pass"}


def judge(tree, exes, m, tests, budget):
    env = dict(os.environ, CARGO_MANIFEST_DIR=tree, **{ENV: str(m["id"])})
    env.pop("DRONESIM_MUTANT_TRACE", None)
    spent = 0.0
    for (k, n), dt in tests:
        res, t = run_test(tree, exes[k], n, env, max(20.0, 5 * dt + 10))
        spent += t
        if res == "fail":
            return "caught", spent, f"{k}::{n}"
        if res == "timeout":
            return "timeout", spent, f"{k}::{n}"
        if spent > budget:
            return "unjudged", spent, f"budget {budget:.0f} s spent after {k}::{n}"
    return ("missed" if tests else "unreached"), spent, None


def run_all(tree, exes, mutants, placed, outdir):
    jobs = int(os.environ.get("SCHEMATA_JOBS", "2"))
    budget = float(os.environ.get("SCHEMATA_BUDGET", "900"))
    tj = os.path.join(outdir, "trace.json")
    if os.environ.get("SCHEMATA_REUSE_TRACE") and os.path.exists(tj):
        # Same HEAD, same mutant set: the same site numbering, so the same trace.
        info = {tuple(k.split("::", 1)): (v[0], v[1], set(v[2])) for k, v in json.load(open(tj)).items()}
        info = {kn: v for kn, v in info.items() if v[0] == "pass"}
        print(f"  trace reused: {len(info)} tests", flush=True)
    else:
        info = trace_pass(tree, exes, outdir, jobs)
    results = {}
    # Each outcome is appended to progress.jsonl as it comes; a rerun into the same OUTDIR at the
    # same HEAD takes those as judged and goes on with the rest (a killed run loses nothing).
    prog = os.path.join(outdir, "progress.jsonl")
    head = sh(["git", "rev-parse", "HEAD"], tree).stdout.strip()
    by_name = {mutants[i]["name"]: i for i in placed}
    if os.path.exists(prog):
        for line in open(prog):
            try:
                d = json.loads(line)
            except ValueError:
                continue
            if d.get("head") == head and d.get("name") in by_name:
                results[by_name[d["name"]]] = tuple(d["result"])
        print(f"  resumed: {len(results)} judged before", flush=True)
    pf = open(prog, "a")
    t0 = time.time()
    with cf.ThreadPoolExecutor(max_workers=jobs) as ex:
        futs = {}
        for i in placed:
            if i in results:
                continue
            m = mutants[i]
            tests = sorted(((kn, v[1]) for kn, v in info.items() if m["site"] in v[2]), key=lambda x: x[1])
            futs[ex.submit(judge, tree, exes, m, tests, budget)] = i
        for n, fu in enumerate(cf.as_completed(futs), 1):
            i = futs[fu]
            results[i] = fu.result()
            pf.write(json.dumps({"head": head, "name": mutants[i]["name"], "result": list(results[i])}) + "\n")
            pf.flush()
            if n % 50 == 0 or results[i][0] != "caught":
                print(f"  [{n}/{len(placed)} {time.time() - t0:.0f} s] {results[i][0]} {results[i][1]:.1f} s "
                      f"{mutants[i]['name']}", flush=True)
    return results


def write_outcomes(outdir, mutants, results, fallback, head, why):
    groups = {"caught": [], "missed": [], "unreached": [], "timeout": [], "unjudged": [], "fallback": []}
    for i, (res, _, _) in sorted(results.items()):
        groups[res].append(mutants[i]["name"])
    groups["fallback"] = [mutants[i]["name"] for i in fallback]
    for k, v in groups.items():
        open(os.path.join(outdir, k + ".txt"), "w").write("".join(x + "\n" for x in v))
    json.dump({"head": head, "results": {mutants[i]["name"]: r for i, r in results.items()},
               "fallback": groups["fallback"],
               "fallback_why": {mutants[i]["name"]: why[i] for i in fallback},
               "duplicated": [mutants[i]["name"] for i in mutants if mutants[i].get("dup")]}, open(os.path.join(outdir, "outcomes.json"), "w"), indent=1)
    print({k: len(v) for k, v in groups.items()})


if __name__ == "__main__":
    main()
