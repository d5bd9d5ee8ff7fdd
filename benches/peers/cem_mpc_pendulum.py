"""CEM-MPC of the pendulum swing-up in numpy, the protocol of ../../../shared/peers/python/cem_bench.py
part (b) applied to Gymnasium's Pendulum-v1 (the peer for `benches/mpc.rs`, group
`mpc_pendulum`).

Pendulum-v1: g = 10, m = l = 1, dt = 0.05, torque clipped to [-2, 2], speed to [-8, 8];
omega' = clip(omega + (3 g / (2 l) sin(theta) + 3 / (m l^2) u) dt), theta' = theta + omega' dt;
stage cost wrap(theta)^2 + 0.1 omega^2 + 0.001 u^2. From hanging down (pi, 0), 100
closed-loop steps, horizon 30, population 500, elites 50, 5 CEM iterations per step. The
mean is warm-started by shifting the previous plan (last entry 0); the spread restarts
at 2 (the torque half-width) for the first plan and at 0.6 for every later one (mbrl-mpc's
defaults: 1 and 0.3 of the half-width); samples are clipped to [-2, 2]. A sequence is
scored by sum_{t<H} c(x_t, u_t) (the cost of the state it acts in).

    ~/.peers-venv/bin/python benches/peers/cem_mpc_pendulum.py
"""
import json
import time

import numpy as np

DT, G, M, L, UMAX, WMAX = 0.05, 10.0, 1.0, 1.0, 2.0, 8.0


def wrap(th):
    return (th + np.pi) % (2 * np.pi) - np.pi


def step(th, w, u):
    u = np.clip(u, -UMAX, UMAX)
    w = np.clip(w + (3 * G / (2 * L) * np.sin(th) + 3.0 / (M * L * L) * u) * DT, -WMAX, WMAX)
    return th + w * DT, w


def cost(th, w, u):
    return wrap(th) ** 2 + 0.1 * w * w + 0.001 * np.clip(u, -UMAX, UMAX) ** 2


def rollout_cost(th0, w0, U):
    th = np.full(U.shape[0], th0)
    w = np.full(U.shape[0], w0)
    J = np.zeros(U.shape[0])
    for t in range(U.shape[1]):
        u = U[:, t]
        J += cost(th, w, u)
        th, w = step(th, w, u)
    return J


def mpc_run(H=30, pop=500, n_elite=50, iters=5, steps=100, seed=0):
    rng = np.random.default_rng(seed)
    th, w = np.pi, 0.0
    mean = np.zeros(H)
    total = 0.0
    t0 = time.perf_counter()
    for k in range(steps):
        mu, sd = mean.copy(), np.full(H, 2.0 if k == 0 else 0.6)
        for _ in range(iters):
            U = np.clip(mu + sd * rng.standard_normal((pop, H)), -UMAX, UMAX)
            elite = U[np.argsort(rollout_cost(th, w, U))[:n_elite]]
            mu, sd = elite.mean(axis=0), elite.std(axis=0)
        u = float(mu[0])
        total += float(cost(th, w, u))
        th, w = step(th, w, u)
        th, w = float(th), float(w)
        mean = np.append(mu[1:], 0.0)
    return time.perf_counter() - t0, total, th, w


if __name__ == "__main__":
    runs = [mpc_run() for _ in range(3)]
    t, total, th, w = min(runs)
    print(json.dumps({"bench": "cem_mpc_pendulum", "params": {"horizon": 30, "population": 500,
                      "elites": 50, "cem_iters": 5, "steps": 100, "repeats": 3},
                      "seconds": t, "total_cost": total, "final_state": [th, w],
                      "planning_steps_per_second": 100 / t}))
