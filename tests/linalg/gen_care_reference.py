#!/usr/bin/python3
"""Reference data for the CARE tests: scipy.linalg.solve_continuous_are on

1. the CAREX benchmark examples of size <= 10 (P. Benner, A. J. Laub, V. Mehrmann, "A
   collection of benchmark examples for the numerical solution of algebraic Riccati
   equations I: continuous-time case", TU Chemnitz-Zwickau SPC 95_22, 1995), with their
   default parameters, as scipy's own test suite states them (test_solvers.py);
2. random stabilizable problems (fixed seed) of sizes 1..8;
3. random dual (Kalman) problems, solved as scipy's CARE of (A^T, C^T, Qn, Rn).

Writes tests/linalg/data/care_reference.json (committed; regenerate with
`/usr/bin/python3 tests/linalg/gen_care_reference.py`). Floats are written with repr, so
they round-trip exactly.
"""
import json
import os
import sys

import numpy as np
import scipy
from scipy.linalg import block_diag, solve, solve_continuous_are


def carex_cases():
    """(name, A, B, Q, R, well_conditioned) for the CAREX examples of size <= 10.

    well_conditioned is False where scipy's test suite marks the example as a known
    failure for residual accuracy (#7: B of size 1e-6, nearly uncontrollable; #12: data
    spread over 12 orders of magnitude)."""
    c = []
    c.append(("carex1", np.diag([1.0], 1), np.array([[0.0], [1.0]]), block_diag(1.0, 2.0),
              np.array([[1.0]]), True))
    c.append(("carex2", np.array([[4.0, 3.0], [-4.5, -3.5]]), np.array([[1.0], [-1.0]]),
              np.array([[9.0, 6.0], [6.0, 4.0]]), np.array([[1.0]]), True))
    c.append(("carex3",
              np.array([[0, 1, 0, 0],
                        [0, -1.89, 0.39, -5.53],
                        [0, -0.034, -2.98, 2.43],
                        [0.034, -0.0011, -0.99, -0.21]]),
              np.array([[0, 0], [0.36, -1.6], [-0.95, -0.032], [0.03, 0]]),
              np.array([[2.313, 2.727, 0.688, 0.023],
                        [2.727, 4.271, 1.148, 0.323],
                        [0.688, 1.148, 0.313, 0.102],
                        [0.023, 0.323, 0.102, 0.083]]),
              np.eye(2), True))
    c.append(("carex4",
              np.array([[-0.991, 0.529, 0, 0, 0, 0, 0, 0],
                        [0.522, -1.051, 0.596, 0, 0, 0, 0, 0],
                        [0, 0.522, -1.118, 0.596, 0, 0, 0, 0],
                        [0, 0, 0.522, -1.548, 0.718, 0, 0, 0],
                        [0, 0, 0, 0.922, -1.64, 0.799, 0, 0],
                        [0, 0, 0, 0, 0.922, -1.721, 0.901, 0],
                        [0, 0, 0, 0, 0, 0.922, -1.823, 1.021],
                        [0, 0, 0, 0, 0, 0, 0.922, -1.943]]),
              np.array([[3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
                        [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96]]).T * 0.001,
              np.array([[1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.1],
                        [0.0, 1.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0],
                        [0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0, 0.0],
                        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                        [0.5, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0],
                        [0.0, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 0.0],
                        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0],
                        [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1]]),
              np.eye(2), True))
    c.append(("carex5",
              np.array([[-4.019, 5.120, 0., 0., -2.082, 0., 0., 0., 0.870],
                        [-0.346, 0.986, 0., 0., -2.340, 0., 0., 0., 0.970],
                        [-7.909, 15.407, -4.069, 0., -6.450, 0., 0., 0., 2.680],
                        [-21.816, 35.606, -0.339, -3.870, -17.800, 0., 0., 0., 7.390],
                        [-60.196, 98.188, -7.907, 0.340, -53.008, 0., 0., 0., 20.400],
                        [0, 0, 0, 0, 94.000, -147.200, 0., 53.200, 0.],
                        [0, 0, 0, 0, 0, 94.000, -147.200, 0, 0],
                        [0, 0, 0, 0, 0, 12.800, 0.000, -31.600, 0],
                        [0, 0, 0, 0, 12.800, 0.000, 0.000, 18.800, -31.600]]),
              np.array([[0.010, -0.011, -0.151],
                        [0.003, -0.021, 0.000],
                        [0.009, -0.059, 0.000],
                        [0.024, -0.162, 0.000],
                        [0.068, -0.445, 0.000],
                        [0.000, 0.000, 0.000],
                        [0.000, 0.000, 0.000],
                        [0.000, 0.000, 0.000],
                        [0.000, 0.000, 0.000]]),
              np.eye(9), np.eye(3), True))
    # carex6 is 30x30: beyond the size-10 selection.
    c.append(("carex7", np.array([[1, 0], [0, -2.]]), np.array([[1e-6], [0]]),
              np.ones((2, 2)), np.array([[1.0]]), False))
    c.append(("carex8", block_diag(-0.1, -0.02), np.array([[0.100, 0.000], [0.001, 0.010]]),
              np.array([[100, 1000], [1000, 10000.0]]),
              np.ones((2, 2)) + block_diag(1e-6, 0), True))
    c.append(("carex9", np.array([[0, 1e6], [0, 0]]), np.array([[0], [1.]]), np.eye(2),
              np.array([[1.0]]), True))
    c.append(("carex10", np.array([[1.0000001, 1], [1., 1.0000001]]), np.eye(2), np.eye(2),
              np.eye(2), True))
    c.append(("carex11", np.array([[3, 1.], [4, 2]]), np.array([[1], [1.]]),
              np.array([[-11, -5], [-5, -2.]]), np.array([[1.0]]), True))
    T = np.array([[1., -2., -2.], [-2., 1., -2.], [-2., -2., 1.]])
    c.append(("carex12",
              np.array([[7000000., 2000000., -0.],
                        [2000000., 6000000., -2000000.],
                        [0., -2000000., 5000000.]]) / 3,
              np.eye(3), T.dot(np.diag([1e-6, 1, 1e6])).dot(T) / 9, np.eye(3) * 1e6, False))
    c.append(("carex13",
              np.array([[0, 0.4, 0, 0],
                        [0, 0, 0.345, 0],
                        [0, -0.524e6, -0.465e6, 0.262e6],
                        [0, 0, 0, -1e6]]),
              np.array([[0, 0, 0, 1e6]]).T, np.diag([1., 0, 1, 0]), np.array([[1.0]]), True))
    c.append(("carex14",
              np.array([[-1e-6, 1, 0, 0],
                        [-1, -1e-6, 0, 0],
                        [0, 0, 1e-6, 1],
                        [0, 0, -1, 1e-6]]),
              np.ones((4, 1)), np.ones((4, 4)), np.array([[1.0]]), True))
    return c


def residual(a, b, q, r, x):
    """Relative residual as difflock defines it (Frobenius norms of the terms)."""
    g = b.dot(solve(r, b.T))
    atx, xa, xgx = a.T.dot(x), x.dot(a), x.dot(g).dot(x)
    den = sum(np.linalg.norm(t) for t in (q, atx, xa, xgx))
    return float(np.linalg.norm(atx + xa - xgx + q) / den)


def mat(m):
    return [[float(v) for v in row] for row in np.atleast_2d(m)]


def entry(name, a, b, q, r, x, **extra):
    d = {"name": name, "A": mat(a), "B": mat(b), "Q": mat(q), "R": mat(r), "X": mat(x),
         "scipy_residual": residual(a, b, q, r, x)}
    d.update(extra)
    return d


def random_problems(rng, count):
    out = []
    for k in range(count):
        n = 1 + k % 8
        m = 1 + k % 3
        a = rng.standard_normal((n, n))  # about half of these are unstable
        b = rng.standard_normal((n, m))  # generic: (A, B) controllable
        c = rng.standard_normal((max(1, n - 1), n))
        q = c.T.dot(c) + 1e-2 * np.eye(n)
        w = rng.standard_normal((m, m))
        r = w.dot(w.T) + 0.5 * np.eye(m)
        x = solve_continuous_are(a, b, q, r)
        out.append(entry("random%d" % k, a, b, q, r, x))
    return out


def kalman_problems(rng, count):
    """Dual problems: P solves A P + P A^T - P C^T Rn^-1 C P + Qn = 0; L = P C^T Rn^-1."""
    out = []
    for k in range(count):
        n = 2 + k % 7
        p = 1 + k % 3
        a = rng.standard_normal((n, n))
        c = rng.standard_normal((p, n))
        w = rng.standard_normal((n, n))
        qn = w.dot(w.T) + 1e-2 * np.eye(n)
        v = rng.standard_normal((p, p))
        rn = v.dot(v.T) + 0.5 * np.eye(p)
        pp = solve_continuous_are(a.T, c.T, qn, rn)
        gain = pp.dot(c.T).dot(np.linalg.inv(rn))
        out.append({"name": "kalman%d" % k, "A": mat(a), "C": mat(c), "Qn": mat(qn),
                    "Rn": mat(rn), "P": mat(pp), "L": mat(gain)})
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out_path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "data",
                                                                  "care_reference.json")
    rng = np.random.default_rng(20260101)
    carex = []
    for name, a, b, q, r, wc in carex_cases():
        x = solve_continuous_are(a, b, q, r)
        carex.append(entry(name, a, b, q, r, x, well_conditioned=wc))
    data = {
        "generator": "tests/linalg/gen_care_reference.py",
        "scipy_version": scipy.__version__,
        "numpy_version": np.__version__,
        "carex": carex,
        "random": random_problems(rng, 40),
        "kalman": kalman_problems(rng, 12),
    }
    with open(out_path, "w") as fh:
        json.dump(data, fh, indent=1)
        fh.write("\n")
    for c in carex:
        print("%-8s n=%d scipy relative residual %.2e" % (c["name"], len(c["A"]),
                                                            c["scipy_residual"]))


if __name__ == "__main__":
    main()
