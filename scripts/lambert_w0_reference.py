#!/usr/bin/env python3
"""Reference values of the principal Lambert W, W0(x), for the tests of
src/theory/delay.rs (tests/data/lambert_w0_mpmath.txt).

Each line is `x re im`: x a double, re and im the real and imaginary parts of
W0(x) computed by mpmath.lambertw at 200 bits and rounded once to the nearest
double. The points are drawn (fixed seed) in the five regions whose step
budgets the tests check (drawn: |x| in 1e-14..1e-6, of which the test's
one-step region is |x| < 1e-8); within 1e-3 of the branch point -1/e
(both sides); the rest of |e x + 1| < 0.5; the rest of (-1/e, 3); and far out,
x >= 3 or x <= -1.5/e up to the largest doubles.

    pip install mpmath && python3 scripts/lambert_w0_reference.py > tests/data/lambert_w0_mpmath.txt
"""
import random

import mpmath

mpmath.mp.prec = 200
rng = random.Random(20261222)
INV_E = float(1 / mpmath.e)
E = float(mpmath.e)
xs = set()


def add(x):
    xs.add(float(x))


for _ in range(40):  # |x| < 1e-6, both signs
    add(rng.choice((-1, 1)) * 10 ** rng.uniform(-14, -6))
for _ in range(120):  # within 1e-3 of -1/e, both sides, log-spaced
    add(-INV_E + rng.choice((-1, 1)) * 10 ** rng.uniform(-16, -3))
while len(xs) < 320:  # the rest of the series region |e x + 1| < 0.5
    x = rng.uniform(-1.5 / E, -0.5 / E)
    if abs(E * x + 1) >= 1e-3:
        add(x)
while len(xs) < 480:  # the rest of (-1/e, 3)
    x = rng.uniform(-0.5 / E, 3.0)
    if abs(x) >= 1e-6:
        add(x)
for _ in range(100):  # far out, positive
    add(10 ** rng.uniform(0.48, 308.2))
for _ in range(100):  # far out, negative
    add(-(10 ** rng.uniform(-0.26, 308.2)))
for x in (-INV_E, 3.0, -0.5 / E, 5e-324, -5e-324, 1.7976931348623157e308,
          -1.7976931348623157e308, 1e154, -1e154, 1e155, -1e155):
    add(x)
for x in sorted(xs):
    w = mpmath.mpc(mpmath.lambertw(mpmath.mpf(x), 0))
    print(f"{x!r} {float(w.real)!r} {float(w.imag)!r}")
