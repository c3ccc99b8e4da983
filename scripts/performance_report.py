#!/usr/bin/env python3
"""Runs the benchmarks and writes docs/performance.md from their JSON.

    /usr/bin/python3 scripts/performance_report.py --build build \
        --out docs/performance.md [--min_time 0.2] [--ablation results.json]

Every figure in the page comes from the benchmark JSON of this run (kept
beside the page as performance.json); nothing is typed in by hand. Medians
of --repetitions repetitions, randomly interleaved across the benchmarks of
one binary, are used; the machine is shared, so ratios measured in the same
run are the meaningful figures.
"""
import argparse
import json
import os
import platform
import subprocess
import sys


def run(binary, filt, min_time, reps):
    # Repetitions in random interleaving: a slow spell of the shared machine
    # then falls on repetitions of several benchmarks, not on all of one, and
    # the medians (and their ratios) move less with it.
    out = subprocess.run(
        [binary, f"--benchmark_filter={filt}", f"--benchmark_min_time={min_time}",
         f"--benchmark_repetitions={reps}", "--benchmark_report_aggregates_only=true",
         "--benchmark_enable_random_interleaving=true",
         "--benchmark_format=json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def medians(report):
    """name -> median real time in microseconds (aggregate 'median' rows)."""
    res = {}
    for b in report["benchmarks"]:
        if b.get("aggregate_name", "median") != "median":
            continue
        name = b.get("run_name", b["name"])
        t = b["real_time"]
        unit = b.get("time_unit", "us")
        scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[unit]
        res[name] = t * scale
        for k in ("iterations_avg", "evaluations"):
            pass
    return res


def counters(report, name, key):
    for b in report["benchmarks"]:
        if b.get("run_name", b["name"]) == name and b.get("aggregate_name", "median") == "median":
            return b.get(key)
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="docs/performance.md")
    ap.add_argument("--min_time", default="0.2")
    ap.add_argument("--repetitions", type=int, default=3)
    ap.add_argument("--notes", default="docs/performance_notes.md",
                    help="markdown appended after the tables (the profile's findings)")
    ap.add_argument("--from_json", default="",
                    help="re-render the page from a saved performance.json instead of running")
    args = ap.parse_args()
    b = os.path.join(args.build, "bench")
    raw = {}
    if args.from_json:
        with open(args.from_json) as f:
            raw = json.load(f)
    else:
        collect(raw, b, args)
    render(raw, args)
    return 0


def collect(raw, b, args):
    raw["mpc_steps"] = run(os.path.join(b, "mpc_benchmark"), "BM_ControlStep", args.min_time, args.repetitions)
    raw["mpc_fill"] = run(os.path.join(b, "mpc_benchmark"), "BM_WindowFillStep", args.min_time, args.repetitions)
    raw["mpc_solve"] = run(os.path.join(b, "mpc_benchmark"),
                           "BM_Solve/ut/dr_cvar_bound/(sqp|ceres_al|ceres_penalty|ipopt)/K:30/M:50|"
                           "BM_Solve/ut/dr_cvar_bound/(sqp|ceres_al)|BM_Propagate/ut", args.min_time, args.repetitions)
    raw["gp"] = run(os.path.join(b, "gp_benchmark"),
                    "BM_GpPredictJacobians|BM_GpWindowUpdate|BM_SparseGpPredictJacobians|BM_GpResidualModelPredict",
                    args.min_time, args.repetitions)
    # The run's own settings and machine, so that a page re-rendered with
    # --from_json names the command and the CPU that measured it.
    raw["options"] = {"build": args.build, "min_time": args.min_time,
                      "repetitions": args.repetitions}
    raw["machine"] = machine_info()
    with open(os.path.splitext(args.out)[0] + ".json", "w") as f:
        json.dump(raw, f, indent=1)


def machine_info():
    """The CPU's model, vector extensions and caches (Linux), for the page."""
    info = {"cores": os.cpu_count(),
            "model": platform.processor() or platform.machine()}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                key, value = key.strip(), value.strip()
                if key == "model name":
                    info["model"] = value
                elif key == "cpu family":
                    info["family"] = value
                elif key == "model":
                    info["model_number"] = value
                elif key == "flags":
                    flags = set(value.split())
                    info["vector"] = ("AVX-512" if "avx512f" in flags else
                                      "AVX2 and FMA, no AVX-512" if "avx2" in flags
                                      else "no AVX2")
                    break
    except OSError:
        pass
    caches = []
    base = "/sys/devices/system/cpu/cpu0/cache"
    for index in sorted(os.listdir(base)) if os.path.isdir(base) else []:
        try:
            with open(os.path.join(base, index, "level")) as f:
                level = f.read().strip()
            with open(os.path.join(base, index, "type")) as f:
                kind = f.read().strip()
            with open(os.path.join(base, index, "size")) as f:
                size = f.read().strip()
        except OSError:
            continue
        if kind != "Instruction":
            caches.append(f"L{level} {'data ' if kind == 'Data' else ''}{size}")
    info["caches"] = ", ".join(caches)
    return info


def machine_line(raw):
    m = raw.get("machine")
    if not m:  # pages measured before the machine was recorded
        return "not recorded in the JSON"
    detail = [f"family {m['family']} model {m['model_number']}"] if "family" in m else []
    detail += [m[k] for k in ("vector", "caches") if m.get(k)]
    return f"{m['cores']} cores, {m['model']}" + (f" ({'; '.join(detail)})" if detail else "")


def render(raw, args):
    med = {}
    for key, r in raw.items():
        if key not in ("options", "machine"):
            med.update(medians(r))
    opts = raw.get("options", {"build": args.build, "min_time": args.min_time,
                               "repetitions": args.repetitions})
    # Control steps: the median over the 150 timed steps of the segment (the
    # benchmark's counter, in ms), median over the repetitions.
    step = {}
    for bm in raw["mpc_steps"]["benchmarks"]:
        if bm.get("aggregate_name", "median") != "median":
            continue
        name = bm.get("run_name", bm["name"]).replace("/iterations:1", "")
        step[name] = {k: bm.get(k) for k in ("median_ms", "p95_ms", "mean_ms", "fallback_stages",
                                             "evaluations", "jacobian_evaluations",
                                             "learn_ms", "forecast_ms", "solver_ms",
                                             "evaluation_ms", "linear_solver_ms")}

    def g(name):
        return med.get(name)

    def solve(sv, k, m=50, variant=""):  # a DR-UT-MPC BM_Solve's name
        return f"BM_Solve/ut/dr_cvar_bound/{sv}/{variant}K:{k}/M:{m}"

    def sc(sname, key):  # a counter of a BM_Solve run
        return counters(raw["mpc_solve"], sname, key)

    def ms(v):
        return "-" if v is None else f"{v / 1e3:.2f} ms"

    def us(v):
        return "-" if v is None else f"{v:.1f} us"

    def ratio(a, c):
        return "-" if a is None or c is None or c == 0 else f"{a / c:.2f}"

    def verdict(ok):
        return "met" if ok else "**not met**"

    def sm(name):  # median step time in microseconds
        v = step.get("BM_ControlStep/" + name, {}).get("median_ms")
        return None if v is None else v * 1e3

    dr = sm("dr-ut-mpc")
    van = sm("vanilla-mpc")
    ip = sm("dr-ut-mpc@ipopt")
    pen = sm("dr-ut-mpc@ceres_penalty")
    al = dr  # the presets solve with ceres_al
    sq = sm("dr-ut-mpc@sqp")
    rti = sm("dr-ut-mpc@sqp:2")
    van_sq, van_rti = sm("vanilla-mpc@sqp"), sm("vanilla-mpc@sqp:2")
    # Studies of Ceres' configuration (other iterates than the presets'):
    # the line search backtracking on values alone, the dogleg trust region,
    # the normal equations.
    studies = (("quadratic_line_search", "Ceres' line search backtracking on values only (quadratic)"),
               ("bisection_line_search", "Ceres' line search backtracking on values only (bisection)"),
               ("dogleg_trust_region", "Ceres' dogleg trust region"),
               ("dense_normal_cholesky", "Ceres' trust-region step from the normal equations (dense_normal_cholesky)"))
    study = [(text, sm(f"dr-ut-mpc/{suffix}"), sm(f"vanilla-mpc/{suffix}"))
             for suffix, text in studies]
    s30 = g("BM_Solve/ut/dr_cvar_bound/ceres_al/K:30/M:50")
    s60 = g("BM_Solve/ut/dr_cvar_bound/ceres_al/K:60/M:50")
    s200 = g("BM_Solve/ut/dr_cvar_bound/ceres_al/K:30/M:200")
    # The same solves with the trust-region step from the normal equations.
    c30, c60, c200 = (g(f"BM_Solve/ut/dr_cvar_bound/ceres_al/dense_normal_cholesky/K:{k}/M:{m}")
                      for k, m in ((30, 50), (60, 50), (30, 200)))
    # The growth on the instance whose car pulls away (risk constraints
    # inactive at both horizons), with the evaluations each solve made.
    away = {(sv, k): solve(sv, k, variant="pulling_away_car/") for sv in ("ceres_al", "sqp") for k in (30, 60)}
    away_found = all(g(n) is not None and sc(n, "evaluations") is not None for n in away.values())
    def fallbacks(x):  # "N fallback stage(s)" of a step's counters
        fb = x["fallback_stages"]
        return f"{fb:.0f} fallback stage{'' if round(fb) == 1 else 's'}"

    def study_pair(name, suffix):  # a study's step counters and its preset's
        v, w = step.get(f"BM_ControlStep/{name}/{suffix}"), step.get(f"BM_ControlStep/{name}")
        return None if v is None or w is None else (v, w)

    # The sqp presets with the interior-point QP alone (the QP before the
    # dual active set) and with the dual active set started cold: step, QP
    # time per step and fallback stages of each against the presets'.
    def qp_study(name, suffix):
        pair = study_pair(name, suffix)
        if pair is None:
            return None
        def part(x):
            return f"{ms(x['median_ms'] * 1e3)} (QPs {x['linear_solver_ms']:.2f} ms per step, {fallbacks(x)})"
        return (f"`{name[len('dr-ut-mpc'):]}` {part(pair[0])} against {part(pair[1])} "
                "with the presets' warm-started dual active set")
    def qp_study_rows(suffix):
        return [r for r in (qp_study(name, suffix) for name in ("dr-ut-mpc@sqp", "dr-ut-mpc@sqp:2")) if r]
    qp_rows, cold_rows = qp_study_rows("interior_point_qp"), qp_study_rows("cold_qp")
    # A study (other iterates): the warm start's multipliers shifted by one
    # stage with the plan; median and mean step and fallback stages of each
    # method against the presets'.
    def shift_part(name):
        pair = study_pair(name, "shifted_multipliers")
        if pair is None:
            return None
        def part(x):
            return f"{x['median_ms']:.2f} ms (mean {x['mean_ms']:.2f} ms, {fallbacks(x)})"
        return f"`{name}` {part(pair[0])} against {part(pair[1])}"
    shift_rows = [r for r in (shift_part(n) for n in ("dr-ut-mpc", "vanilla-mpc", "dr-ut-mpc@sqp", "dr-ut-mpc@sqp:2")) if r]
    shift_dr, shift_van = sm("dr-ut-mpc/shifted_multipliers"), sm("vanilla-mpc/shifted_multipliers")
    # A study (other iterates): ceres_al with smaller budgets per stage than
    # the presets' 20, for both methods; each with its ratio and IPOPT's.
    def budget_part(b):
        d, v = sm(f"dr-ut-mpc@ceres_al:{b}"), sm(f"vanilla-mpc@ceres_al:{b}")
        if d is None or v is None:
            return None
        return (f"{b} iterations: DR-UT-MPC {ms(d)} ({verdict(d <= 5000)} at 5 ms), Vanilla-MPC {ms(v)}, "
                f"DR-UT / Vanilla {ratio(d, v)}x, ipopt / DR-UT-MPC {ratio(ip, d)}x")
    budget_rows = [r for r in (budget_part(b) for b in (10, 5)) if r]
    # The step at which the windows fill (the hyperparameter fit), with the
    # fit on one and on two threads (the same closed loop).
    def fill(threads):  # (step, fit) in ms, or None without the benchmark
        name = f"BM_WindowFillStep/dr-ut-mpc/threads:{threads}/iterations:3"
        report = raw.get("mpc_fill", {"benchmarks": []})
        v = tuple(counters(report, name, k) for k in ("fill_step_ms", "fill_learn_ms"))
        return None if None in v else v
    fill1, fill2 = fill(1), fill(2)
    # The same fill with the fit in the background (fit_delay 5), the steps
    # around it at the scenario's pace: the step that starts the fit, the one
    # that takes it up, and the slowest paced step.
    paced = tuple(counters(raw.get("mpc_fill", {"benchmarks": []}),
                           "BM_WindowFillStep/dr-ut-mpc/paced/fit_delay:5/iterations:3", k)
                  for k in ("fit_start_step_ms", "take_up_step_ms", "worst_paced_step_ms"))
    paced = None if None in paced else paced
    p30 = g("BM_Propagate/ut/K:30/M:50")
    p60 = g("BM_Propagate/ut/K:60/M:50")
    p200 = g("BM_Propagate/ut/K:30/M:200")
    sparse = g("BM_SparseGpPredictJacobians/m:50")
    exact50 = g("BM_GpPredictJacobians/M:50")

    lines = [
        "# Performance",
        "",
        "Written by `scripts/performance_report.py` from the benchmark JSON of one",
        f"run (`{os.path.basename(os.path.splitext(args.out)[0])}.json` beside this page); regenerate, do not edit.",
        f"Machine: {machine_line(raw)}; shared with other work while measured,",
        "so the ratios (measured in the same run) mean more than the absolute times.",
        f"Command: `/usr/bin/python3 scripts/performance_report.py --build {opts['build']} --min_time {opts['min_time']} --repetitions {opts['repetitions']}`",
        "(control steps: the median over 150 timed steps of one closed-loop segment, steps 60 to 210 of seed 3,",
        "median over the repetitions; other figures: the mean over a benchmark run's iterations, median over",
        "repetitions; the repetitions of one binary's benchmarks randomly interleaved; wall time). The presets solve with `ceres_al` (20 iterations per stage); `@sqp` with 6;",
        "`@sqp:2` is the real-time iteration, 2 SQP iterations per stage.",
        "",
        "## Targets",
        "",
        "| target | measured | verdict |",
        "|---|---|---|",
        f"| DR-UT-MPC control step (window update, obstacle forecast, solve), K = 30, M = 50, `intersection_left_turn`: <= 5 ms | {ms(dr)} | {verdict(dr is not None and dr <= 5000)} |",
        f"| the same with `@sqp` (6 SQP iterations per stage) | {ms(sq)} | {verdict(sq is not None and sq <= 5000)} |",
        f"| the same with `@sqp:2` (real-time iteration, 2 SQP iterations per stage) | {ms(rti)} | {verdict(rti is not None and rti <= 5000)} |",
        f"| `ceres_al` >= 10x faster per step than `ipopt` | ipopt {ms(ip)} / ceres_al {ms(al)} = {ratio(ip, al)}x | {verdict(ip is not None and al is not None and ip >= 10 * al)} |",
        f"| `ceres_penalty` >= 10x faster per step than `ipopt` | ipopt {ms(ip)} / ceres_penalty {ms(pen)} = {ratio(ip, pen)}x | {verdict(ip is not None and pen is not None and ip >= 10 * pen)} |",
        f"| DR-UT-MPC per step <= 5x Vanilla-MPC | {ms(dr)} / {ms(van)} = {ratio(dr, van)}x | {verdict(dr is not None and van is not None and dr <= 5 * van)} |",
    ] + ([
        f"| (not a target) the same with `sqp` for both, and with the real-time iteration `sqp:2` for both | "
        f"{ms(sq)} / {ms(van_sq)} = {ratio(sq, van_sq)}x; {ms(rti)} / {ms(van_rti)} = {ratio(rti, van_rti)}x | - |"
    ] if van_sq is not None and van_rti is not None else []) + ([
        "| (not a target; a study, other iterates) `ceres_al` with a smaller iteration budget per stage than "
        "the presets' 20 | " + "; ".join(budget_rows) + " | - |"
    ] if budget_rows else []) + ([
        "| (not a target) the slowest step of a learned run, the one at which the windows fill and the GP "
        "hyperparameters are fitted (DR-UT-MPC, seed 3), with the fit on one and on two threads (the same closed loop) | "
        f"{fill1[0]:.2f} ms (fit {fill1[1]:.2f} ms) / {fill2[0]:.2f} ms (fit {fill2[1]:.2f} ms) = {ratio(fill1[0], fill2[0])}x | - |"
    ] if fill1 and fill2 else []) + ([
        "| (not a target; a study, other iterates) the same with the fit on a thread of its own, taken up 5 "
        "stages (0.5 s) after it starts (`fit_delay` 5), the steps 45 to 64 one control period apart as on the car | "
        f"the step that starts the fit {paced[0]:.2f} ms, the one that takes it up {paced[1]:.2f} ms, "
        f"the slowest paced step {paced[2]:.2f} ms ({verdict(paced[2] <= 100.0)} at the 100 ms period)"
        + (f", against {fill1[0]:.2f} ms for the step that fits within it" if fill1 else "") + " | - |"
    ] if paced else []) + [
        f"| (not a target; a study, other iterates) the two with {text} | {ms(d)} / {ms(v)} = {ratio(d, v)}x; DR-UT-MPC {ratio(d, dr)}x its step with the presets' settings | - |"
        for text, d, v in study if d is not None
    ] + [
        f"| (not a target) `sqp` against `ipopt` per step | ipopt {ms(ip)} / sqp {ms(sq)} = {ratio(ip, sq)}x | - |",
        f"| (not a target) `sqp:2` against `ipopt` per step | ipopt {ms(ip)} / sqp:2 {ms(rti)} = {ratio(ip, rti)}x | - |",
    ] + ([
        "| (not a target; a study, other iterates) the same with the interior-point QP alone, the QP of `sqp` "
        "before the dual active set | " + "; ".join(qp_rows) + " | - |"
    ] if qp_rows else []) + ([
        "| (not a target; a study, the same iterates up to round-off) the same with the dual active set started "
        "cold at every QP, the QP of `sqp` before its warm start | " + "; ".join(cold_rows) + " | - |"
    ] if cold_rows else []) + ([
        "| (not a target; a study, other iterates) the warm start's multipliers shifted by one stage with the plan "
        f"(DR-UT / Vanilla {ratio(shift_dr, shift_van)}x) | " + "; ".join(shift_rows) + " | - |"
    ] if shift_rows else []) + [
        f"| K = 60 <= 2.2x K = 30 (warm-started DR-UT-MPC solve, ceres_al) | {ms(s60)} / {ms(s30)} = {ratio(s60, s30)}x | {verdict(s60 is not None and s30 is not None and s60 <= 2.2 * s30)} |",
        f"| M = 200 <= 6x M = 50 (same solve) | {ms(s200)} / {ms(s30)} = {ratio(s200, s30)}x | {verdict(s200 is not None and s30 is not None and s200 <= 6 * s30)} |",
    ] + ([
        f"| (not a target; a study, other iterates) the same solves with Ceres' trust-region step from the normal equations (dense_normal_cholesky) | K = 60 / K = 30: {ms(c60)} / {ms(c30)} = {ratio(c60, c30)}x; M = 200 / M = 50: {ms(c200)} / {ms(c30)} = {ratio(c200, c30)}x; K = 30, M = 50: {ratio(c30, s30)}x the presets' solve | - |"
    ] if c30 is not None else []) + ([
        "| (not a target; a study, another instance) K = 60 / K = 30 where the car pulls away, so that no horizon comes near it |"
        + " " + "; ".join(f"{sv}: {ms(g(away[sv, 60]))} / {ms(g(away[sv, 30]))} = {ratio(g(away[sv, 60]), g(away[sv, 30]))}x"
                    f" ({sc(away[sv, 60], 'evaluations'):.0f} / {sc(away[sv, 30], 'evaluations'):.0f} evaluations)"
                    for sv in ("ceres_al", "sqp")) + " | - |"
    ] if away_found else []) + [
        f"| sparse GP (m = 50 at a 2000-point window) <= 2x exact GP at M = 50, per prediction with Jacobians | {us(sparse)} / {us(exact50)} = {ratio(sparse, exact50)}x | {verdict(sparse is not None and exact50 is not None and sparse <= 2 * exact50)} |",
        "",
        "## Control step per preset (`mpc_benchmark --benchmark_filter=BM_ControlStep`)",
        "",
        "| preset | median per step | p95 | mean | fallback stages of 150 | evaluations per step (with sensitivities) |",
        "|---|---|---|---|---|---|",
    ]
    for m in sorted(step):
        v = step[m]
        fmtv = lambda x: "-" if x is None else f"{x:.2f} ms"
        fb = v.get("fallback_stages")
        ev, jev = v.get("evaluations"), v.get("jacobian_evaluations")
        evs = "-" if ev is None or jev is None else f"{ev:.1f} ({jev:.1f})"
        lines.append(f"| {m.replace('BM_ControlStep/', '')} | {fmtv(v['median_ms'])} | {fmtv(v['p95_ms'])} | "
                     f"{fmtv(v['mean_ms'])} | {'-' if fb is None else f'{fb:.0f}'} | {evs} |")
    # The controller's phases (means per timed step, so that they add up to
    # the mean step); absent from benchmark JSON written before they existed.
    phased = [m for m in sorted(step) if step[m].get("solver_ms") is not None]
    if phased:
        lines += ["", "## Where the control step goes (means per step)", "",
                  "The controller times its phases (`StageReport`): the learning windows' update with any",
                  "hyperparameter refits, the obstacle forecast, and the solver's `Solve`; \"rest of the stage\" is its",
                  "set-up (reference, lane corridor) and the checks of the returned plan. Means over the 150",
                  "timed steps, median over the repetitions; each column's median is taken on its own, so a",
                  "row need not add up exactly."]
        # Within the solver (SolverSummary): the model evaluations and the
        # solver's linear algebra; absent from JSON written before them.
        split = all(step[m].get("evaluation_ms") is not None for m in phased)
        if split:
            lines += ["Within the solver: its model evaluations, and its own linear algebra (the linear solver of",
                      "Ceres' trust-region steps, the QPs of `sqp`, the solves of IPOPT's primal-dual system), with",
                      "their shares of the solver's time."]
        lines += ["", "| preset | mean step | learning | forecast | solver |"
                  + (" evaluations | linear algebra |" if split else "") + " rest of the stage |",
                  "|---|---|---|---|---|" + ("---|---|" if split else "") + "---|"]
        for m in phased:
            # BM_ControlStep writes the phases with the mean step.
            v = step[m]
            total = v["mean_ms"]
            parts = [v["learn_ms"], v["forecast_ms"], v["solver_ms"]]
            cells = [f"{x:.2f} ms" + (f" ({100 * x / total:.0f} %)" if total else "")
                     for x in parts]
            if split:
                solver = v["solver_ms"]
                for x in (v["evaluation_ms"], v.get("linear_solver_ms", -1.0)):
                    cells.append("-" if x < 0 else f"{x:.2f} ms" + (f" ({100 * x / solver:.0f} %)" if solver else ""))
            lines.append(f"| {m.replace('BM_ControlStep/', '')} | {total:.2f} ms | "
                         f"{' | '.join(cells)} | {total - sum(parts):.2f} ms |")
    lines += ["", "## Scaling of the DR-UT-MPC solve and of one UT propagation with sensitivities", "",
              "Each timed solve solves the next stage (the ego and the obstacle one control period on) from the",
              "shifted plan of a reference solve of the instance (budget 500 iterations), as the closed loop does;",
              "\"reference\" gives that solve's iterations, whether it converged (c) or not (n), and its",
              "constraint violation where it ended infeasible. The K = 60 horizon closes in on the instance's car",
              "(the risk constraints are active there, and inactive at K = 30); the study in the targets' table",
              "measures the growth where they are inactive at both.", "",
              "| K | M | ceres_al solve | iterations | reference | sqp solve | iterations | reference | propagation |",
              "|---|---|---|---|---|---|---|---|---|"]

    def reference(sname):
        it = sc(sname, "reference_iterations")
        conv = sc(sname, "reference_converged")
        if it is None:
            return "-"
        # Where it ended infeasible, by how much (absent from older JSON).
        viol = sc(sname, "reference_violation")
        infeasible = f", violation {viol:.3g}" if viol else ""
        return f"{it:.0f} ({'c' if conv else 'n'}{infeasible})"

    for k, m in [(10, 50), (30, 25), (30, 50), (30, 100), (30, 200), (60, 50)]:
        row = f"| {k} | {m} |"
        for sv in ["ceres_al", "sqp"]:
            sname = f"BM_Solve/ut/dr_cvar_bound/{sv}/K:{k}/M:{m}"
            it = counters(raw["mpc_solve"], sname, "iterations")
            row += f" {ms(g(sname))} | {'-' if it is None else f'{it:.1f}'} | {reference(sname)} |"
        lines.append(row + f" {us(g(f'BM_Propagate/ut/K:{k}/M:{m}'))} |")
    # Where a solve's time goes at K = 30 and K = 60 (SolverSummary's split),
    # on the fixed instance and on the one whose car pulls away.
    split_rows = []
    for label, infix, solvers in (("fixed", "", ("ceres_al", "sqp")),
                                  ("car pulling away", "pulling_away_car/", ("ceres_al", "sqp")),
                                  ("fixed, interior-point QP", "interior_point_qp/", ("sqp",)),
                                  ("fixed, dual active set started cold", "cold_qp/", ("sqp",))):
        for sv in solvers:
            for k in (30, 60):
                sname = solve(sv, k, variant=infix)
                t, ev, la = g(sname), sc(sname, "evaluation_ms"), sc(sname, "linear_solver_ms")
                n_ev = sc(sname, "evaluations")
                if t is None or ev is None or la is None:
                    continue
                total = t / 1e3  # ms
                split_rows.append(f"| {label} | {sv} | {k} | {total:.2f} ms | {n_ev:.0f} | {ev:.2f} ms ({100 * ev / total:.0f} %) | "
                                  f"{la:.2f} ms ({100 * la / total:.0f} %) | {total - ev - la:.2f} ms |")
    if split_rows:
        lines += ["", "## Where a solve goes at K = 30 and K = 60 (M = 50)", "",
                  "The solves of the scaling table and of the study instance whose car pulls away (the risk",
                  "constraints inactive at both horizons), and the fixed instance's `sqp` solves with the",
                  "interior-point QP alone (the QP before the dual active set; other iterates) and with the",
                  "dual active set started cold at every QP (before its warm start), split as",
                  "`SolverSummary` reports them: the model",
                  "evaluations, the solver's linear algebra (Ceres' linear solver, the QPs of `sqp`), and the rest.",
                  "The split is the mean over a benchmark run's solves, the solve time the median over the",
                  "repetitions, so the rest is approximate.", "",
                  "| instance | solver | K | solve | evaluations | in evaluations | in linear algebra | rest |",
                  "|---|---|---|---|---|---|---|---|"] + split_rows
    lines += ["", "## One warm-started solve of the fixed DR-UT-MPC instance per solver (K = 30, M = 50)", "",
              "| solver | solve | iterations | evaluations | reference |", "|---|---|---|---|---|"]
    for sv in ["sqp", "ceres_al", "ceres_penalty", "ipopt"]:
        sname = f"BM_Solve/ut/dr_cvar_bound/{sv}/K:30/M:50"
        it = counters(raw["mpc_solve"], sname, "iterations")
        ev = counters(raw["mpc_solve"], sname, "evaluations")
        lines.append(f"| {sv} | {ms(g(sname))} | {'-' if it is None else f'{it:.0f}'} | "
                     f"{'-' if ev is None else f'{ev:.0f}'} | {reference(sname)} |")
    lines += ["", "## Gaussian process (`gp_benchmark`)", "", "| benchmark | median |", "|---|---|"]
    for n in sorted(k for k in med if k.startswith("BM_Gp") or k.startswith("BM_Sparse")):
        lines.append(f"| `{n}` | {us(med[n])} |")
    lines.append("")
    if args.notes and os.path.exists(args.notes):
        with open(args.notes) as f:
            lines.append(f.read())
    with open(args.out, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
