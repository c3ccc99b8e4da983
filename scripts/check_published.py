#!/usr/bin/python3
"""Checks that this build reproduces the published closed-loop results.

Runs the ablation runner on the given methods and seeds with --no_timing and
the run settings of a published ablation JSON (docs/data/, the data behind
docs/results.md and Table I), then compares every run's record with the same
method and seed there, field by field, outside the timing fields. Exit code 0
when every compared run is identical to the bit, 1 when one differs (the
differing fields are listed), 2 on bad arguments or a failed ablation run.

    /usr/bin/python3 scripts/check_published.py --ablation build/bench/ablation \\
        [--data docs/data/ablation_intersection_left_turn.json] \\
        [--methods vanilla-mpc,dr-ut-mpc] [--seeds 1] [--first_seed 0]

The published tables come from the GCC build with RISKMPC_NATIVE_ARCH (the
default): a clang or portable build rounds differently and is expected to
differ (docs/reliability.md, "Compilers" and "Across CPUs").
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Fields that depend on the machine's speed or on the order of the jobs.
IGNORED = {"job", "stage_time_ms_mean", "stage_time_ms_max"}


def ablation_flags(published):
    flags = [f"--scenario={published['scenario']}",
             f"--steps={published['steps']}"]
    if published.get("stop_on_collision"):
        flags.append("--stop_on_collision")
    if published.get("min_lengthscale", 0.0):
        flags.append(f"--min_lengthscale={published['min_lengthscale']!r}")
    for key, default in (("ego_features", "identity"),
                         ("obstacle_features", "obstacle_xyv")):
        if published.get(key, default) != default:
            flags.append(f"--{key}={published[key]}")
    # Files without the keys used the presets' values, the defaults.
    for key in ("epsilon", "theta"):
        if key in published:
            flags.append(f"--{key}={published[key]!r}")
    if published.get("ceres_line_search") is False:
        flags.append("--no_ceres_line_search")
    # Ceres' settings, where a study changed them from the presets'.
    for key, default in (("ceres_line_search_interpolation", "cubic"),
                         ("ceres_trust_region", "levenberg_marquardt"),
                         ("ceres_linear_solver", "dense_qr")):
        value = published.get(key, default)
        if value != default:
            flags.append(f"--{key}={value}")
    # The files written before the key solved sqp's QPs with the interior-
    # point method.
    qp = published.get("sqp_qp_solver", "interior_point")
    if qp != "dual_active_set":
        flags.append(f"--sqp_qp_solver={qp}")
    if published.get("shift_multipliers", False):
        flags.append("--shift_multipliers")
    for key in ("fit_delay", "refit_every"):
        if published.get(key, 0):
            flags.append(f"--{key}={published[key]}")
    if published.get("refit_models", "all") != "all":
        flags.append(f"--refit_models={published['refit_models']}")
    return flags


def differences(ours, theirs):
    """Names of the fields of one run record that differ."""
    keys = (set(ours) | set(theirs)) - IGNORED
    return sorted(k for k in keys if ours.get(k) != theirs.get(k))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ablation", default=os.path.join(ROOT, "build/bench/ablation"))
    parser.add_argument("--data", default=os.path.join(
        ROOT, "docs/data/ablation_intersection_left_turn.json"))
    parser.add_argument("--methods", default="",
                        help="comma-separated (default: every method of --data)")
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--first_seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()

    with open(args.data) as f:
        published = json.load(f)
    runs = {(r["method"], r["seed"]): r
            for m in published["results"] for r in m["runs_detail"]}
    methods = args.methods or ",".join(m["method"] for m in published["results"])
    wanted = [(m, s) for m in methods.split(",")
              for s in range(args.first_seed, args.first_seed + args.seeds)]
    missing = [k for k in wanted if k not in runs]
    if args.seeds < 1 or missing:
        print(f"not in {args.data}: {missing}" if missing else "--seeds must be >= 1",
              file=sys.stderr)
        return 2

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "ablation.json")
        cmd = [args.ablation, *ablation_flags(published), f"--methods={methods}",
               f"--seeds={args.seeds}", f"--first_seed={args.first_seed}",
               f"--jobs={args.jobs}", "--no_timing", "--format=json", "--quiet",
               f"--output={out}"]
        if subprocess.run(cmd).returncode != 0:
            print("ablation failed: " + " ".join(cmd), file=sys.stderr)
            return 2
        with open(out) as f:
            ours = json.load(f)

    failed = 0
    for m in ours["results"]:
        for run in m["runs_detail"]:
            key = (run["method"], run["seed"])
            diff = differences(run, runs[key])
            if diff:
                failed += 1
                print(f"{key[0]} seed {key[1]}: differs in " + ", ".join(
                    f"{k} ({run.get(k)!r} against {runs[key].get(k)!r})" for k in diff))
            else:
                print(f"{key[0]} seed {key[1]}: identical")
    count = sum(len(m["runs_detail"]) for m in ours["results"])
    print(f"{count - failed} of {count} runs identical to {os.path.relpath(args.data, ROOT)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
