#!/usr/bin/python3
"""Times riskmpc's GP prediction against scikit-learn's, side by side.

Both sides use the same data (the formulas of bench/gp_benchmark.cc), M = 50
training points in d = 6, kernel ConstantKernel(1) * RBF(ones(6)) +
WhiteKernel(0.01) at fixed hyperparameters, and predict the mean and the
standard deviation (riskmpc: the variance) of the same batches of B inputs.
riskmpc is timed by the gp_benchmark binary (BM_GpPredictBatch: blocked
batch prediction; BM_GpPredictBatchPointwise: one allocation-free Predict per
input), scikit-learn by process CPU time around predict(X, return_std=True).
CPU time on both sides, so that load from other processes counts less.
The two sides alternate (--rounds, default 3) and each side's smallest time
over all rounds is compared; the speed-ups within each round are printed
too.

    /usr/bin/python3 scripts/compare_sklearn_gp.py --benchmark build/bench/gp_benchmark
"""
import argparse
import json
import subprocess
import time

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

D = 6


def inputs(m):
    i = np.arange(m)[:, None] + 1.0
    j = np.arange(D)[None, :]
    return 2.0 * np.sin(1.7 * i * (j + 1) + 0.3 * j)


def targets(x):
    return 0.1 * np.cos(3.0 * x[:, 0]) + np.sin(x).sum(axis=1)


def queries(b):
    i = np.arange(b)[:, None] + 1.0
    j = np.arange(D)[None, :]
    return 2.0 * np.sin(0.37 * i * (j + 2) + 1.1)


def time_sklearn(gp, xq, min_seconds):
    gp.predict(xq, return_std=True)  # warm up
    best = float("inf")
    for _ in range(5):
        n = 0
        start = time.process_time()
        while True:
            gp.predict(xq, return_std=True)
            n += 1
            elapsed = time.process_time() - start
            if elapsed >= min_seconds / 5:
                break
        best = min(best, elapsed / n)
    return best * 1e6  # microseconds


def time_riskmpc(binary, min_time):
    """Smallest CPU time of 3 repetitions per benchmark, in microseconds."""
    out = subprocess.run(
        [binary, "--benchmark_filter=^BM_GpPredictBatch(Pointwise)?/",
         "--benchmark_format=json", "--benchmark_repetitions=3",
         f"--benchmark_min_time={min_time}"],
        check=True, capture_output=True, text=True).stdout
    results = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        name = b["run_name"]  # e.g. BM_GpPredictBatch/M:50/B:13
        kind = "pointwise" if "Pointwise" in name else "batch"
        batch = int(name.split("B:")[1])
        assert b["time_unit"] == "us"
        key = (kind, batch)
        results[key] = min(results.get(key, float("inf")), b["cpu_time"])
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--benchmark", default="build/bench/gp_benchmark")
    parser.add_argument("--min-time", type=float, default=0.3)
    parser.add_argument("--rounds", type=int, default=3,
                        help="alternations of the two sides; each side's "
                        "smallest time over them is reported")
    args = parser.parse_args()

    x = inputs(50)
    y = targets(x)
    kernel = ConstantKernel(1.0) * RBF(np.ones(D)) + WhiteKernel(0.01)
    gp = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None).fit(x, y)
    sizes = (1, 13, 100, 1000)
    # The machine's speed drifts over minutes, so the two sides alternate and
    # each keeps its best time (scikit-learn's best of 5 per round, riskmpc's
    # best of 3 repetitions per round).
    ours, sk, per_round = {}, {}, []
    for _ in range(args.rounds):
        mine = time_riskmpc(args.benchmark, args.min_time)
        theirs = {b: time_sklearn(gp, queries(b), args.min_time)
                  for b in sizes}
        per_round.append(
            {b: theirs[b] / min(mine[("batch", b)], mine[("pointwise", b)])
             for b in sizes})
        for key, value in mine.items():
            ours[key] = min(ours.get(key, float("inf")), value)
        for b, value in theirs.items():
            sk[b] = min(sk.get(b, float("inf")), value)
    print("| B | scikit-learn predict (us) | riskmpc PredictBatch (us) | "
          "riskmpc Predict loop (us) | speed-up (best riskmpc) |")
    print("|---:|---:|---:|---:|---:|")
    for b in sizes:
        batch, loop = ours[("batch", b)], ours[("pointwise", b)]
        print(f"| {b} | {sk[b]:.1f} | {batch:.1f} | {loop:.1f} | "
              f"{sk[b] / min(batch, loop):.1f}x |")
    print()
    print("Speed-up within each round: " + "; ".join(
        " / ".join(f"{r[b]:.1f}x" for b in sizes) for r in per_round) +
        f" (B = {' / '.join(str(b) for b in sizes)}).")


if __name__ == "__main__":
    main()
