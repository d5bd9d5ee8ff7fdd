"""scipy's dual_annealing on 10-D Rastrigin (box [-5.12, 5.12]), beside mbrl's
GeneralizedAnnealing (benches/optim.rs, group gsa_rastrigin_10d).

Two protocols, seeds 0..19, scipy defaults otherwise (maxiter=1000, local search on,
L-BFGS-B with finite-difference gradients, counted in nfev):
* "default": the full run, as peers/python/anneal_bench.py times it (seed 0 only there).
* "to_1e-8": the callback stops the run as soon as the best f found is below 1e-8, the same
  stopping rule as the mbrl benchmark. scipy calls the callback after each improvement of
  the best point (annealing or local search), so nfev is the count at that moment.

Run: ~/.peers-venv/bin/python benches/peers/dual_annealing_to_target.py
Prints one JSON line per protocol with per-seed nfev, f and seconds, and their medians.
"""
import json
import time

import numpy as np
from scipy.optimize import dual_annealing

D = 10
SEEDS = range(20)


def rastrigin(x):
    return 10.0 * D + np.sum(x * x - 10.0 * np.cos(2 * np.pi * x))


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def run(stop_at_target):
    rows = []
    for seed in SEEDS:
        cb = (lambda x, f, context: f < 1e-8) if stop_at_target else None
        t0 = time.perf_counter()
        r = dual_annealing(rastrigin, [(-5.12, 5.12)] * D, seed=seed, callback=cb)
        rows.append({"seed": seed, "seconds": time.perf_counter() - t0, "f": float(r.fun),
                     "nfev": int(r.nfev), "nit": int(r.nit)})
    hits = [r for r in rows if r["f"] < 1e-8]
    print(json.dumps({
        "bench": "dual_annealing_rastrigin_10d_" + ("to_1e-8" if stop_at_target else "default"),
        "scipy": __import__("scipy").__version__,
        "reached_1e-8": len(hits),
        "nfev_median": median([r["nfev"] for r in rows]),
        "nfev_median_of_hits": median([r["nfev"] for r in hits]) if hits else None,
        "seconds_median": median([r["seconds"] for r in rows]),
        "seconds_total": sum(r["seconds"] for r in rows),
        "runs": rows,
    }), flush=True)


if __name__ == "__main__":
    run(stop_at_target=True)
    run(stop_at_target=False)
