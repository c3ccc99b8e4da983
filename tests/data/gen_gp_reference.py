#!/usr/bin/python3
"""Writes tests/data/gp_reference.json: scikit-learn GP values on fixed data.

Run with Debian's interpreter and python3-sklearn:
    /usr/bin/python3 tests/data/gen_gp_reference.py
The C++ tests read the JSON file; they need no Python.

Kernel: ConstantKernel * RBF(ARD or single lengthscale) + WhiteKernel, alpha=0
(no extra diagonal term), so sf2 = constant_value, l = length_scale,
sn2 = noise_level. sklearn's predictive std with a WhiteKernel includes the
noise (riskmpc's GpVariance::kWithNoise).
"""
import json
import os

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

rng = np.random.RandomState(20240601)
M, D, Q = 40, 6, 15
X = rng.uniform(-2.0, 2.0, size=(M, D))
Xq = rng.uniform(-2.5, 2.5, size=(Q, D))


def f0(x):
    return (np.sin(x[:, 0]) + 0.5 * np.cos(x[:, 1] * x[:, 2]) +
            0.3 * x[:, 3] ** 2 - 0.2 * x[:, 4] + 0.1 * x[:, 5])


def f1(x):
    return 2.0 + np.tanh(x[:, 0] - x[:, 5]) + 0.4 * x[:, 2] * x[:, 3]


Y = np.column_stack([f0(X), f1(X)]) + 0.05 * rng.standard_normal((M, 2))


def kernel(sf2, ls, sn2):
    return ConstantKernel(sf2) * RBF(length_scale=ls) + WhiteKernel(sn2)


def fixed_case(name, sf2, ls, sn2, normalize_y):
    case = {"name": name, "signal_variance": sf2,
            "lengthscales": list(np.atleast_1d(ls)), "noise_variance": sn2,
            "normalize_y": normalize_y, "outputs": []}
    for o in range(Y.shape[1]):
        gp = GaussianProcessRegressor(kernel(sf2, ls, sn2), alpha=0.0,
                                      optimizer=None, normalize_y=normalize_y)
        gp.fit(X, Y[:, o])
        mean, std = gp.predict(Xq, return_std=True)
        lml, grad = gp.log_marginal_likelihood(gp.kernel_.theta,
                                               eval_gradient=True)
        case["outputs"].append({"mean": mean.tolist(), "std": std.tolist(),
                                "theta": gp.kernel_.theta.tolist(),
                                "lml": float(lml),
                                "lml_gradient": grad.tolist()})
    return case


cases = [
    fixed_case("ard", 1.3, [1.1, 0.9, 1.5, 2.0, 1.2, 3.0], 0.01, False),
    fixed_case("ard_normalized", 0.8, [1.4, 1.0, 1.7, 2.2, 0.9, 2.5], 0.02,
               True),
    fixed_case("isotropic", 1.1, 1.6, 0.03, False),
]

# One optimiser run per output (default bounds 1e-5..1e5, 5 restarts): the
# best log marginal likelihood riskmpc must match or beat.
optimized = []
for o in range(Y.shape[1]):
    gp = GaussianProcessRegressor(kernel(1.0, np.ones(D), 0.1), alpha=0.0,
                                  n_restarts_optimizer=5, random_state=0)
    gp.fit(X, Y[:, o])
    optimized.append({"lml": float(gp.log_marginal_likelihood_value_),
                      "theta": gp.kernel_.theta.tolist()})

out = {"X": X.tolist(), "Y": Y.tolist(), "Xq": Xq.tolist(), "cases": cases,
       "optimized": optimized}
path = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                    "gp_reference.json")
with open(path, "w") as f:
    json.dump(out, f, indent=1)
print("wrote", path)
