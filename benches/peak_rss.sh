#!/usr/bin/env bash
# Peak resident memory of `dronesim WORLD --duration D` for short and long
# runs: rows stream to trajectory.csv, so memory stays flat in the run's
# length. Usage: benches/peak_rss.sh [WORLD] [DURATIONS...]
# (defaults: worlds/octahedron.ron, 10 and 1000 s). Builds --release first.
set -euo pipefail
cd "$(dirname "$0")/.."
world=${1:-worlds/octahedron.ron}
shift || true
durations=${*:-10 1000}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for d in $durations; do
  python3 - "$world" "$d" "$out/run-$d" <<'PY'
import resource, subprocess, sys, time, os
world, d, out = sys.argv[1:]
t = time.time()
subprocess.run(["target/release/dronesim", world, "--duration", d, "--out", out, "--quiet"], check=True)
wall = time.time() - t
rss_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
csv = os.path.getsize(os.path.join(out, "trajectory.csv"))
print(f"{world} --duration {d}: peak RSS {rss_kib / 1024:.1f} MiB, trajectory.csv {csv / 1e6:.1f} MB, {wall:.2f} s")
PY
done
