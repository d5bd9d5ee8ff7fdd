"""Writes the data of ../../../shared/peers/python/gp_bench.py (scikit-learn's GP
benchmark) to text files, so that benches/uncertainty.rs fits exactly the same points.

Run: ~/.peers-venv/bin/python benches/data/gp_data.py   (from the repository root)

It repeats gp_bench.run's draws: rng = default_rng(0); X = rng.uniform(-3, 3, (n, d));
y = f(X) + 0.1 * rng.standard_normal(n); Xt = rng.uniform(-3, 3, (1000, d)); f(Xt).
Each file holds one line "n d n_test", then n lines "x_1 .. x_d y", then n_test lines
"x_1 .. x_d f(x)", every number with 17 significant digits.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "peers", "python"))
from gp_bench import N_TEST, NOISE_SD, SEED, f  # noqa: E402

for n, d in [(200, 1), (1000, 1), (3000, 1), (1000, 4)]:
    rng = np.random.default_rng(SEED)
    X = rng.uniform(-3, 3, size=(n, d))
    y = f(X) + NOISE_SD * rng.standard_normal(n)
    Xt = rng.uniform(-3, 3, size=(N_TEST, d))
    ft = f(Xt)
    path = os.path.join(os.path.dirname(__file__), f"gp_n{n}_d{d}.txt")
    with open(path, "w") as out:
        out.write(f"{n} {d} {N_TEST}\n")
        for row, v in zip(X, y):
            out.write(" ".join(f"{a:.17g}" for a in [*row, v]) + "\n")
        for row, v in zip(Xt, ft):
            out.write(" ".join(f"{a:.17g}" for a in [*row, v]) + "\n")
    print(path)
