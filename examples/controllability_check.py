#!/usr/bin/env python3
"""An independent check of Assumption 4 over a recorded trajectory (numpy, no armbench code).

Reads DIR/trajectory.csv written by `armbench run` (columns t, q1..qm, dq1..dqm, ..., rho1..rhom)
and computes, at every sample, the extreme eigenvalues of  alpha*G*rho + rho*G^T*alpha  with
  paper-arm3:  G = b*M(q)^-1, M(q) from the planar arm's Lagrangian (Table I), alpha = (Alpha);
  paper-mimo2: G = b*g(x, t) of (afs1), alpha = (exa2);
or alpha = I with --identity. Prints the smallest margin, where it is negative, and the fraction
of samples where the condition fails.

  controllability_check.py arm3|mimo2 DIR [--identity] [--polarity -1]
"""
import argparse
import csv
import math

import numpy as np

# Table I: m_i, l_i, l_ci, I_i (about the COM).
MASS, LENGTH, COM, INERTIA, GRAVITY = [0.5] * 3, [1.0] * 3, [0.5] * 3, [1.5, 1.0, 0.5], 9.81


def arm_mass_matrix(q):
    """M(q) of the planar 3-link arm with relative angles: sum_k m_k Jv_k^T Jv_k + I_k Jw_k^T Jw_k."""
    theta = np.cumsum(q)
    mass = np.zeros((3, 3))
    for k in range(3):
        jv = np.zeros((2, 3))
        for j in range(k + 1):
            # d p_k / d q_j: every link from j to k rotates with q_j.
            for i in range(j, k + 1):
                r = COM[i] if i == k else LENGTH[i]
                jv[0, j] += -r * math.sin(theta[i])
                jv[1, j] += r * math.cos(theta[i])
        jw = np.array([1.0 if j <= k else 0.0 for j in range(3)])
        mass += MASS[k] * jv.T @ jv + INERTIA[k] * np.outer(jw, jw)
    return mass


def arm_alpha(q, t):  # (Alpha)
    return np.array([[0.6 + 0.05 * math.sin(t), 0.01 * math.sin(q[0]), 0.0],
                     [0.01 * math.sin(q[0]), 0.2 + 0.05 * math.cos(t), 0.01 * math.sin(q[1])],
                     [0.0, 0.01 * math.sin(q[1]), 0.2 - 0.05 * math.tanh(t)]])


def mimo_gain(x1, x2, t):  # g of (afs1)
    return np.array([[2 + 0.1 * math.cos(t), 2 + 0.1 * math.cos(x1[0] * x2[0])],
                     [2 + 0.1 * math.sin(x1[1] * x2[1]), 3 + 0.1 * math.sin(t)]])


def mimo_alpha(x1, t):  # (exa2)
    return np.array([[1 + 0.1 * math.sin(t), 0.1 * math.sin(x1[0])],
                     [0.1 * math.sin(x1[0]), 0.4 + 0.1 * math.cos(t)]])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plant", choices=["arm3", "mimo2"])
    parser.add_argument("dir")
    parser.add_argument("--identity", action="store_true", help="alpha = I instead of the paper's")
    parser.add_argument("--polarity", type=float, default=1.0, help="b (default +1)")
    args = parser.parse_args()
    m = 3 if args.plant == "arm3" else 2
    with open(f"{args.dir}/trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    times, lo, hi = [], [], []
    for row in rows:
        t = float(row["t"])
        q = np.array([float(row[f"q{i + 1}"]) for i in range(m)])
        dq = np.array([float(row[f"dq{i + 1}"]) for i in range(m)])
        rho = np.diag([float(row[f"rho{i + 1}"]) for i in range(m)])
        if args.plant == "arm3":
            gain, alpha = np.linalg.inv(arm_mass_matrix(q)), arm_alpha(q, t)
        else:
            gain, alpha = mimo_gain(q, dq, t), mimo_alpha(q, t)
        if args.identity:
            alpha = np.eye(m)
        big_g = args.polarity * gain
        eig = np.linalg.eigvalsh(alpha @ big_g @ rho + rho @ big_g.T @ alpha)
        times.append(t)
        lo.append(eig[0])
        hi.append(eig[-1])
    lo, hi, times = np.array(lo), np.array(hi), np.array(times)
    # The margin in the run's direction (the sign of the trace at t = 0): lambda_min for a
    # positive definite matrix, -lambda_max for a negative definite one.
    margin = lo if lo[0] + hi[0] > 0 else -hi
    bad = margin <= 0
    print(f"samples {len(times)}, t in [{times[0]:.4g}, {times[-1]:.4g}] s")
    print(f"lambda*_m in [{lo.min():.6g}, {lo.max():.6g}], lambda*_M in [{hi.min():.6g}, {hi.max():.6g}]")
    print(f"smallest margin {margin.min():.6g} at t = {times[margin.argmin()]:.4g} s")
    print(f"fraction failing {bad.mean():.6g}")
    if bad.any():
        print(f"fails first at t = {times[bad][0]:.4g} s, last at t = {times[bad][-1]:.4g} s")


if __name__ == "__main__":
    main()
