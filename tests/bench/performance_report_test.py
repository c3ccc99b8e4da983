#!/usr/bin/python3
"""Tests of scripts/performance_report.py: the page rendered from hand-made
benchmark JSON, whose verdicts and ratios are computed here by hand."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "performance_report.py")


def bench(name, time, unit="us", aggregate="median", **counters):
    row = {"name": f"{name}_{aggregate}", "run_name": name, "aggregate_name": aggregate,
           "real_time": time, "time_unit": unit}
    row.update(counters)
    return row


def step(preset, median_ms, mean_ms=None, phases=True, split=True, **counters):
    """A BM_ControlStep median row, and a mean row that must be ignored."""
    name = f"BM_ControlStep/{preset}/iterations:1"
    mean_ms = median_ms if mean_ms is None else mean_ms
    c = {"median_ms": median_ms, "p95_ms": 2 * median_ms, "mean_ms": mean_ms,
         "fallback_stages": 3.0, "evaluations": 10.0, "jacobian_evaluations": 9.0}
    if phases:
        c.update(learn_ms=0.1 * mean_ms, forecast_ms=0.05 * mean_ms, solver_ms=0.8 * mean_ms)
    if phases and split:
        # Half the solver's time in evaluations, a quarter in its linear
        # algebra (-1, not reported, for the ipopt row: shown as "-").
        c.update(evaluation_ms=0.4 * mean_ms,
                 linear_solver_ms=-1.0 if preset.endswith("ipopt") else 0.2 * mean_ms)
    c.update(counters)
    wrong = dict(c, median_ms=1e6, mean_ms=1e6)
    return [bench(name, 1.0, "ms", **c), bench(name, 1.0, "ms", "mean", **wrong)]


def raw_run(dr_ms=4.0, vanilla_ms=1.0, ipopt_ms=50.0, phases=True, k60_ms=8.0,
            exact_us=1.0, sparse_us=2.0, split=True):
    steps = []
    for preset, t in (("dr-ut-mpc", dr_ms), ("vanilla-mpc", vanilla_ms),
                      ("dr-ut-mpc@ipopt", ipopt_ms), ("dr-ut-mpc@ceres_penalty", 6.0),
                      ("dr-ut-mpc@sqp", 5.0), ("dr-ut-mpc@sqp:2", 2.0)):
        steps += step(preset, t, phases=phases, split=split)
    solve = "BM_Solve/ut/dr_cvar_bound/ceres_al"
    return {
        "mpc_steps": {"benchmarks": steps},
        # K = 30 in microseconds, K = 60 in milliseconds: the units convert.
        "mpc_solve": {"benchmarks": [
            bench(f"{solve}/K:30/M:50", 4000.0, iterations=20.0, reference_iterations=17.0,
                  reference_converged=1.0, evaluations=21.0, evaluation_ms=2.0,
                  linear_solver_ms=1.0),
            bench(f"{solve}/K:30/M:50", 1.0, aggregate="mean"),
            bench(f"{solve}/K:60/M:50", k60_ms, "ms", iterations=20.0,
                  reference_iterations=500.0, reference_converged=0.0),
            bench(f"{solve}/K:30/M:200", 24.0, "ms"),
            bench(f"{solve}/K:30/M:100", 9.0, "ms", iterations=16.0, reference_iterations=25.0,
                  reference_converged=0.0, reference_violation=0.0),
            bench(f"{solve}/K:10/M:50", 1.0, "ms", iterations=13.0, reference_iterations=500.0,
                  reference_converged=0.0, reference_violation=0.0483),
            bench("BM_Propagate/ut/K:30/M:50", 300.0),
        ]},
        "gp": {"benchmarks": [
            bench("BM_GpPredictJacobians/M:50", exact_us * 1000.0, "ns"),
            bench("BM_SparseGpPredictJacobians/m:50", sparse_us),
        ]},
        "options": {"build": "build", "min_time": "0.05", "repetitions": 5},
        "machine": {"cores": 2, "model": "Test CPU"},
    }


def render(raw):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "run.json")
        with open(path, "w") as f:
            json.dump(raw, f)
        out = os.path.join(d, "page.md")
        subprocess.run([sys.executable, SCRIPT, "--from_json", path, "--out", out,
                        "--notes", os.path.join(d, "no_notes.md")],
                       check=True, capture_output=True, text=True)
        with open(out) as f:
            return f.read()


def row(page, start):
    lines = [l for l in page.splitlines() if l.startswith(start)]
    assert len(lines) == 1, (start, lines)
    return lines[0]


class Verdicts(unittest.TestCase):
    def test_targets_met_at_and_below_their_bounds(self):
        # 5 ms exactly, IPOPT exactly 10x, DR-UT exactly 5x Vanilla: met.
        page = render(raw_run(dr_ms=5.0, vanilla_ms=1.0, ipopt_ms=50.0, k60_ms=8.8,
                              exact_us=1.0, sparse_us=2.0))
        self.assertTrue(row(page, "| DR-UT-MPC control step").endswith("| 5.00 ms | met |"))
        self.assertIn("= 10.00x | met |", row(page, "| `ceres_al` >= 10x"))
        self.assertIn("5.00 ms / 1.00 ms = 5.00x | met |", row(page, "| DR-UT-MPC per step <= 5x"))
        # 8.8 ms against 4000 us: 2.20x.
        self.assertIn("8.80 ms / 4.00 ms = 2.20x | met |", row(page, "| K = 60 <= 2.2x"))
        self.assertIn("24.00 ms / 4.00 ms = 6.00x | met |", row(page, "| M = 200 <= 6x"))
        # 1000 ns is 1.0 us.
        self.assertIn("2.0 us / 1.0 us = 2.00x | met |", row(page, "| sparse GP"))

    def test_targets_not_met_just_above_their_bounds(self):
        page = render(raw_run(dr_ms=5.01, vanilla_ms=1.0, ipopt_ms=50.0, k60_ms=8.9,
                              exact_us=1.0, sparse_us=2.1))
        self.assertTrue(row(page, "| DR-UT-MPC control step").endswith("**not met** |"))
        self.assertIn("**not met**", row(page, "| `ceres_al` >= 10x"))  # 9.98x
        self.assertIn("= 5.01x | **not met** |", row(page, "| DR-UT-MPC per step <= 5x"))
        self.assertIn("= 2.23x | **not met** |", row(page, "| K = 60 <= 2.2x"))
        self.assertIn("= 2.10x | **not met** |", row(page, "| sparse GP"))

    def test_uses_the_median_aggregates_only(self):
        page = render(raw_run())
        # The mean rows carry 1e6 ms steps and a 1 us K = 30 solve.
        self.assertIn("| dr-ut-mpc | 4.00 ms | 8.00 ms | 4.00 ms | 3 | 10.0 (9.0) |", page)
        self.assertIn("| 30 | 50 | 4.00 ms | 20.0 | 17 (c) |", page)
        self.assertIn("| 60 | 50 | 8.00 ms | 20.0 | 500 (n) |", page)


class ReferenceSolves(unittest.TestCase):
    def test_names_the_violation_of_an_infeasible_reference_only(self):
        page = render(raw_run())
        self.assertIn("| 10 | 50 | 1.00 ms | 13.0 | 500 (n, violation 0.0483) |", page)
        # Stopped short of convergence, but feasible: no violation named.
        self.assertIn("| 30 | 100 | 9.00 ms | 16.0 | 25 (n) |", page)


class PullingAwayCar(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target; a study, another instance) K = 60 / K = 30")

    def test_gives_each_solvers_growth_and_evaluations(self):
        raw = raw_run()
        away = "BM_Solve/ut/dr_cvar_bound/{}/pulling_away_car/K:{}/M:50"
        raw["mpc_solve"]["benchmarks"] += [
            bench(away.format("ceres_al", 30), 14.0, "ms", evaluations=21.0),
            bench(away.format("ceres_al", 60), 63.0, "ms", evaluations=25.0),
            bench(away.format("sqp", 30), 2000.0, evaluations=3.0),
            bench(away.format("sqp", 60), 9.0, "ms", evaluations=4.0),
        ]
        self.assertIn("ceres_al: 63.00 ms / 14.00 ms = 4.50x (25 / 21 evaluations); "
                      "sqp: 9.00 ms / 2.00 ms = 4.50x (4 / 3 evaluations) | - |",
                      self.study(render(raw)))

    def test_is_left_out_without_its_benchmarks(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class InteriorPointQp(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target; a study, other iterates) the same with the interior-point QP")

    def test_sets_each_sqp_preset_against_its_run_with_the_dual_active_set(self):
        raw = raw_run()
        raw["mpc_steps"]["benchmarks"] += (
            step("dr-ut-mpc@sqp/interior_point_qp", 8.0, fallback_stages=1.0)
            + step("dr-ut-mpc@sqp:2/interior_point_qp", 3.0))
        # The sqp rows of raw_run: 5 and 2 ms, QPs a quarter of the mean
        # step, 3 fallback stages.
        self.assertIn("`@sqp` 8.00 ms (QPs 1.60 ms per step, 1 fallback stage) against "
                      "5.00 ms (QPs 1.00 ms per step, 3 fallback stages) with the presets' warm-started dual active set; "
                      "`@sqp:2` 3.00 ms (QPs 0.60 ms per step, 3 fallback stages) against "
                      "2.00 ms (QPs 0.40 ms per step, 3 fallback stages) with the presets' warm-started dual active set | - |",
                      self.study(render(raw)))

    def test_is_left_out_without_its_benchmarks(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class ColdDualActiveSet(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target; a study, the same iterates up to round-off) the same with the dual "
                   "active set started cold")

    def test_sets_each_sqp_preset_against_its_cold_started_run(self):
        raw = raw_run()
        raw["mpc_steps"]["benchmarks"] += (
            step("dr-ut-mpc@sqp/cold_qp", 6.0)
            + step("dr-ut-mpc@sqp:2/cold_qp", 2.5, fallback_stages=1.0))
        self.assertIn("`@sqp` 6.00 ms (QPs 1.20 ms per step, 3 fallback stages) against "
                      "5.00 ms (QPs 1.00 ms per step, 3 fallback stages) with the presets' warm-started "
                      "dual active set; `@sqp:2` 2.50 ms (QPs 0.50 ms per step, 1 fallback stage) against "
                      "2.00 ms (QPs 0.40 ms per step, 3 fallback stages) with the presets' warm-started "
                      "dual active set | - |",
                      self.study(render(raw)))

    def test_is_left_out_without_its_benchmarks(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class VanillaWithSqp(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target) the same with `sqp` for both")

    def test_gives_the_ratio_for_each_sqp_budget(self):
        raw = raw_run()
        raw["mpc_steps"]["benchmarks"] += (step("vanilla-mpc@sqp", 1.0)
                                           + step("vanilla-mpc@sqp:2", 0.5))
        # raw_run: DR-UT-MPC@sqp 5 ms, @sqp:2 2 ms.
        self.assertIn("| 5.00 ms / 1.00 ms = 5.00x; 2.00 ms / 0.50 ms = 4.00x | - |",
                      self.study(render(raw)))

    def test_is_left_out_without_its_benchmarks(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class SmallerCeresBudgets(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target; a study, other iterates) `ceres_al` with a smaller")

    def test_gives_each_budgets_step_and_ratios(self):
        raw = raw_run()
        raw["mpc_steps"]["benchmarks"] += (
            step("dr-ut-mpc@ceres_al:10", 8.0) + step("vanilla-mpc@ceres_al:10", 2.0)
            + step("dr-ut-mpc@ceres_al:5", 5.0) + step("vanilla-mpc@ceres_al:5", 0.8))
        # raw_run: IPOPT 50 ms.
        self.assertIn("| 10 iterations: DR-UT-MPC 8.00 ms (**not met** at 5 ms), Vanilla-MPC 2.00 ms, "
                      "DR-UT / Vanilla 4.00x, ipopt / DR-UT-MPC 6.25x; 5 iterations: DR-UT-MPC "
                      "5.00 ms (met at 5 ms), Vanilla-MPC 0.80 ms, DR-UT / Vanilla 6.25x, "
                      "ipopt / DR-UT-MPC 10.00x | - |", self.study(render(raw)))

    def test_leaves_out_a_budget_without_both_methods(self):
        raw = raw_run()
        raw["mpc_steps"]["benchmarks"] += (
            step("dr-ut-mpc@ceres_al:10", 8.0) + step("dr-ut-mpc@ceres_al:5", 5.0)
            + step("vanilla-mpc@ceres_al:5", 1.0))
        page = self.study(render(raw))
        self.assertIn("| 5 iterations: DR-UT-MPC 5.00 ms", page)
        self.assertNotIn("10 iterations", page)
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class WindowFillStep(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target) the slowest step of a learned run")

    def test_sets_two_threads_against_one(self):
        raw = raw_run()
        name = "BM_WindowFillStep/dr-ut-mpc/threads:{}/iterations:3"
        raw["mpc_fill"] = {"benchmarks": [
            bench(name.format(1), 1.0, "ms", fill_step_ms=250.0, fill_learn_ms=230.0),
            bench(name.format(1), 1.0, "ms", "mean", fill_step_ms=1e6, fill_learn_ms=1e6),
            bench(name.format(2), 1.0, "ms", fill_step_ms=125.0, fill_learn_ms=105.0)]}
        self.assertIn("| 250.00 ms (fit 230.00 ms) / 125.00 ms (fit 105.00 ms) = 2.00x | - |",
                      self.study(render(raw)))

    def test_is_left_out_without_its_benchmarks(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class PacedWindowFill(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target; a study, other iterates) the same with the fit on a thread")

    def paced(self, worst):
        return bench("BM_WindowFillStep/dr-ut-mpc/paced/fit_delay:5/iterations:3", 1.0, "ms",
                     fit_start_step_ms=3.0, take_up_step_ms=20.0, worst_paced_step_ms=worst)

    def test_gives_the_three_steps_against_the_fill_within_the_stage(self):
        raw = raw_run()
        name = "BM_WindowFillStep/dr-ut-mpc/threads:1/iterations:3"
        raw["mpc_fill"] = {"benchmarks": [
            bench(name, 1.0, "ms", fill_step_ms=250.0, fill_learn_ms=230.0), self.paced(40.0)]}
        self.assertIn("| the step that starts the fit 3.00 ms, the one that takes it up 20.00 ms, the "
                      "slowest paced step 40.00 ms (met at the 100 ms period), against 250.00 ms for "
                      "the step that fits within it | - |", self.study(render(raw)))

    def test_says_not_met_past_the_period_and_stands_alone(self):
        raw = raw_run()
        raw["mpc_fill"] = {"benchmarks": [self.paced(120.0)]}
        self.assertIn("slowest paced step 120.00 ms (**not met** at the 100 ms period) | - |",
                      self.study(render(raw)))

    def test_is_left_out_without_its_benchmark(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class ShiftedMultipliers(unittest.TestCase):
    def study(self, page):
        return row(page, "| (not a target; a study, other iterates) the warm start's multipliers shifted")

    def test_sets_each_method_against_its_presets_run_with_the_ratio(self):
        raw = raw_run()
        raw["mpc_steps"]["benchmarks"] += (
            step("dr-ut-mpc/shifted_multipliers", 3.0, mean_ms=2.5, fallback_stages=1.0)
            + step("vanilla-mpc/shifted_multipliers", 0.5))
        # raw_run: DR-UT-MPC 4 ms, Vanilla-MPC 1 ms, 3 fallback stages each;
        # no sqp study runs, so no sqp parts.
        self.assertIn("(DR-UT / Vanilla 6.00x) | `dr-ut-mpc` 3.00 ms (mean 2.50 ms, 1 fallback stage) "
                      "against 4.00 ms (mean 4.00 ms, 3 fallback stages); `vanilla-mpc` 0.50 ms "
                      "(mean 0.50 ms, 3 fallback stages) against 1.00 ms (mean 1.00 ms, 3 fallback "
                      "stages) | - |", self.study(render(raw)))

    def test_is_left_out_without_its_benchmarks(self):
        with self.assertRaises(AssertionError):
            self.study(render(raw_run()))


class Header(unittest.TestCase):
    def test_names_the_machine_and_the_command_of_the_run(self):
        page = render(raw_run())
        self.assertIn("Machine: 2 cores, Test CPU; shared", page)
        raw = raw_run()
        raw["machine"].update(family="26", model_number="2", vector="AVX-512")
        self.assertIn("Machine: 2 cores, Test CPU (family 26 model 2; AVX-512); shared",
                      render(raw))
        self.assertIn("--build build --min_time 0.05 --repetitions 5`", page)


class Phases(unittest.TestCase):
    def test_tabulates_each_phase_and_the_rest_of_the_mean_step(self):
        # JSON from before the solver's split: the phases alone.
        page = render(raw_run(dr_ms=4.0, split=False))
        self.assertIn("## Where the control step goes (means per step)", page)
        # 10 %, 5 % and 80 % of the 4 ms mean step; the rest is 0.2 ms.
        self.assertIn("| dr-ut-mpc | 4.00 ms | 0.40 ms (10 %) | 0.20 ms (5 %) | "
                      "3.20 ms (80 %) | 0.20 ms |", page)

    def test_splits_the_solver_into_evaluations_and_linear_algebra(self):
        page = render(raw_run(dr_ms=4.0, ipopt_ms=50.0))
        # 1.6 ms and 0.8 ms of the 3.2 ms solver: 50 % and 25 %.
        self.assertIn("| dr-ut-mpc | 4.00 ms | 0.40 ms (10 %) | 0.20 ms (5 %) | "
                      "3.20 ms (80 %) | 1.60 ms (50 %) | 0.80 ms (25 %) | 0.20 ms |", page)
        self.assertIn("| dr-ut-mpc@ipopt | 50.00 ms | 5.00 ms (10 %) | 2.50 ms (5 %) | "
                      "40.00 ms (80 %) | 20.00 ms (50 %) | - | 2.50 ms |", page)

    def test_splits_the_solves_of_the_scaling_study(self):
        page = render(raw_run())
        # 4 ms: 2 ms evaluating, 1 ms in Ceres' linear solver, 1 ms the rest;
        # the K = 60 row has no split counters and is left out.
        self.assertIn("| fixed | ceres_al | 30 | 4.00 ms | 21 | 2.00 ms (50 %) | 1.00 ms (25 %) | 1.00 ms |",
                      page)
        self.assertNotIn("| fixed | ceres_al | 60 |", page)

    def test_leaves_the_table_out_for_runs_without_the_counters(self):
        page = render(raw_run(phases=False))
        self.assertNotIn("Where the control step goes", page)
        self.assertIn("| dr-ut-mpc | 4.00 ms |", page)  # the rest is still there


if __name__ == "__main__":
    unittest.main()
