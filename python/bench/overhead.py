"""What driving dronesim from Python costs: physics steps per second of
rigid N-drone worlds (the `rigid` bench's and benches/scale.sh's scene: N
Crazyflies, dt = 1 ms, control at 100 Hz, random starts in a box, a static
target in a 1 m lattice), run

  cli        `dronesim WORLD --out DIR --quiet --no-replay` (whole process:
             parse, run, trajectory.csv, summary.json, figures)
  run()      `scenario.simulation().run()` (in-process, the world's own law)
  loop       `while sim.step_control(): pass` (one Python call per control
             period, the world's own law)
  py law     `scenario.simulation(law=EnclosingLaw()).run()` (the paper's
             law in NumPy, called at every control update)

Each is timed once per size after one untimed warm-up of the same world
(page cache, CPU caches); not a timed test. Usage:

  python python/bench/overhead.py [--sizes 64 512] [--duration 2] [--cli target/release/dronesim]
"""

import argparse
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import dronesim

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from laws import EnclosingLaw  # noqa: E402


def world_text(n: int, duration: float) -> str:
    """benches/scale.sh's world for n drones (same formation and box)."""
    if n == 6:
        formation = "Octahedron(radius: 1.0)"
    else:
        side = round(n ** (1 / 3))
        s2 = round((2 * n) ** (1 / 3))
        a, b, c = [side] * 3 if side**3 == n else [s2, s2, s2 // 2]
        assert a * b * c == n, f"no lattice for {n}"
        pts = [
            f"({i - (a - 1) / 2}, {j - (b - 1) / 2}, {k - (c - 1) / 2})"
            for i in range(a)
            for j in range(b)
            for k in range(c)
        ]
        formation = "Offsets([" + ", ".join(pts) + "])"
    half = math.cbrt(n) * 1.5 if hasattr(math, "cbrt") else n ** (1 / 3) * 1.5
    return (
        f'(name: "scale{n}", duration: {duration}, dt: 0.001, '
        f'dynamics: Rigid(vehicle: "{ROOT}/vehicles/crazyflie.ron"), '
        f"formation: {formation}, target: Static((0.0, 0.0, 0.0)), "
        f"robots: Random(count: {n}, seed: 7, center: (0.0, 0.0, 0.0), half_extent: ({half}, {half}, {half})))"
    )


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 512])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--cli", default=str(ROOT / "target" / "release" / "dronesim"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for n in args.sizes:
            path = os.path.join(work, f"scale{n}.ron")
            pathlib.Path(path).write_text(world_text(n, args.duration))
            s = dronesim.Scenario.from_file(path)
            steps = s.step_count

            def cli(tag):
                out = os.path.join(work, f"out{n}-{tag}")
                subprocess.run([args.cli, path, "--out", out, "--quiet", "--no-replay"], check=True)

            def run():
                s.simulation().run()

            def loop():
                sim = s.simulation()
                while sim.step_control():
                    pass

            def pylaw():
                sim = s.simulation(law=EnclosingLaw())
                sim.run()
                return sim

            cli("warm")
            hashes = {}
            results = {}
            results["cli"] = timed(lambda: cli("timed"))
            results["run()"] = timed(run)
            results["loop"] = timed(loop)
            holder = {}
            results["py law"] = timed(lambda: holder.setdefault("sim", pylaw()))
            hashes["py law"] = holder["sim"].report()["trajectory_hash"]
            builtin = s.simulation()
            builtin.run()
            hashes["built-in"] = builtin.report()["trajectory_hash"]
            for mode, wall in results.items():
                rows.append((n, mode, wall, steps / wall, n * steps / wall))
            print(
                f"N = {n}: same trajectory (py law vs built-in): {hashes['py law'] == hashes['built-in']}",
                file=sys.stderr,
            )
    print(f"| N | mode | wall (s) | steps/s | drone-steps/s | vs cli |")
    print("|---|---|---|---|---|---|")
    for n, mode, wall, sps, dsps in rows:
        base = next(r for r in rows if r[0] == n and r[1] == "cli")
        print(f"| {n} | {mode} | {wall:.2f} | {sps:,.0f} | {dsps / 1e6:.2f} M | {base[2] / wall:.2f}x |")


if __name__ == "__main__":
    main()
