#!/usr/bin/env bash
# Whole-process scale: `dronesim WORLD` (parse, run, every output file,
# replay.html) for the `rigid` bench's scene — N Crazyflies, dt = 1 ms,
# controller at 100 Hz, random start in a box, enclosing a static target
# in a 1 m lattice (the octahedron for N = 6) — for D simulated seconds.
# Prints wall time, drone-steps/s, real-time factor and peak RSS (total and
# per drone), one line per N.
#
#   benches/scale.sh                 # N = 6 64 512 4096, D = 2 s
#   D=10 benches/scale.sh 512 4096   # chosen sizes and duration
#   benches/scale.sh 16384           # 32 x 32 x 16 lattice
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${*:-6 64 512 4096}
duration=${D:-2}
cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for n in $sizes; do
  python3 - "$n" "$duration" "$PWD" > "$work/scale$n.ron" <<'PY'
import math, sys
n, duration, root = int(sys.argv[1]), sys.argv[2], sys.argv[3]
if n == 6:
    formation = "Octahedron(radius: 1.0)"
else:
    side = round(n ** (1 / 3))
    s2 = round((2 * n) ** (1 / 3))
    sides = [side] * 3 if side ** 3 == n else [s2, s2, s2 // 2]
    a, b, c = sides
    assert a * b * c == n, f"no lattice for {n}"
    pts = [f"({i - (a - 1) / 2}, {j - (b - 1) / 2}, {k - (c - 1) / 2})"
           for i in range(a) for j in range(b) for k in range(c)]
    formation = "Offsets([" + ", ".join(pts) + "])"
half = math.cbrt(n) * 1.5  # libm's cbrt, as the Rust bench: the same box to the bit
print(f'(name: "scale{n}", duration: {duration}, dt: 0.001, '
      f'dynamics: Rigid(vehicle: "{root}/vehicles/crazyflie.ron"), '
      f'formation: {formation}, target: Static((0.0, 0.0, 0.0)), '
      f'robots: Random(count: {n}, seed: 7, center: (0.0, 0.0, 0.0), half_extent: ({half}, {half}, {half})))')
PY
  python3 - "$n" "$duration" "$work" <<'PY'
import os, resource, subprocess, sys, time
n, duration, work = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
t = time.time()
subprocess.run(["target/release/dronesim", f"{work}/scale{n}.ron", "--out", f"{work}/out{n}", "--quiet"], check=True)
wall = time.time() - t
rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
steps = n * round(duration / 1e-3)
print(f"N = {n:5d}: {wall:7.2f} s wall, {steps / wall / 1e6:5.2f} M drone-steps/s, "
      f"real-time factor {duration / wall:7.3f}, peak RSS {rss:7.1f} MiB ({rss * 1024 / n:7.1f} KiB per drone)")
PY
  rm -rf "$work/out$n"
done
