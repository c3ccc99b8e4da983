#!/usr/bin/python3
"""Tests of scripts/compare_ablations.py on hand-made ablation files."""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "compare_ablations.py")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.dont_write_bytecode = True  # nothing written into the source tree
import compare_ablations  # noqa: E402


def report(scenario, runs):
    """An ablation JSON with the given (method, seed, collided, cost, fallbacks)."""
    results = {}
    for method, seed, collided, cost, fallbacks in runs:
        results.setdefault(method, []).append(
            {"method": method, "seed": seed, "collided": collided,
             "total_cost": cost, "fallback_stages": fallbacks})
    return {"scenario": scenario,
            "results": [{"method": m, "runs_detail": r} for m, r in results.items()]}


class SignTest(unittest.TestCase):
    def test_matches_the_binomial_closed_form(self):
        # All n discordant pairs one way: 2 / 2^n.
        self.assertAlmostEqual(compare_ablations.sign_test(0, 3), 0.25)
        self.assertAlmostEqual(compare_ablations.sign_test(5, 0), 2 / 32)
        # 21 against 9: 2 P(X <= 9), X ~ B(30, 1/2).
        expected = 2 * sum(math.comb(30, i) for i in range(10)) / 2 ** 30
        self.assertAlmostEqual(compare_ablations.sign_test(21, 9), expected)
        self.assertAlmostEqual(compare_ablations.sign_test(9, 21), expected)

    def test_is_one_for_balanced_or_no_pairs(self):
        self.assertEqual(compare_ablations.sign_test(0, 0), 1.0)
        self.assertEqual(compare_ablations.sign_test(7, 7), 1.0)


class Compare(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        # Seeds 0..3 of two methods; b collides where a does not and back.
        self.a = self.write("a.json", report("s", [
            ("m1", 0, True, 10.0, 5), ("m1", 1, False, 20.0, 1),
            ("m1", 2, False, 30.0, 0), ("m1", 3, True, 40.0, 2),
            ("m2", 0, False, 1.0, 0), ("m2", 1, False, 3.0, 0)]))
        self.b = self.write("b.json", report("s", [
            ("m1", 0, False, 12.0, 4), ("m1", 1, True, 22.0, 3),
            ("m1", 2, False, 36.0, 1), ("m1", 3, True, 41.0, 2),
            ("m2", 0, False, 2.0, 1), ("m2", 2, False, 9.0, 0)]))

    def tearDown(self):
        self.dir.cleanup()

    def write(self, name, content):
        path = os.path.join(self.dir.name, name)
        with open(path, "w") as f:
            json.dump(content, f)
        return path

    def run_script(self, *args):
        return subprocess.run([sys.executable, SCRIPT, *args],
                              capture_output=True, text=True)

    def test_pairs_runs_by_method_and_seed(self):
        rows, unpaired = compare_ablations.compare(
            compare_ablations.load_runs([self.a]), compare_ablations.load_runs([self.b]))
        by = {r["method"]: r for r in rows}
        m1 = by["m1"]
        self.assertEqual(m1["runs"], 4)
        self.assertEqual(m1["collisions"], [2, 2])
        self.assertEqual(m1["discordant"], [1, 1])
        self.assertEqual(m1["sign_test_p"], 1.0)
        # Seed 2 is the only run with no collision in either.
        self.assertEqual(m1["clean_runs"], 1)
        self.assertEqual(m1["mean_cost_clean"], [30.0, 36.0])
        self.assertEqual(m1["fallback_stages"], [8, 10])
        # m2 seed 1 is only in a, seed 2 only in b: left out and counted.
        self.assertEqual(by["m2"]["runs"], 1)
        self.assertEqual(by["m2"]["mean_cost_clean"], [1.0, 2.0])
        self.assertEqual(unpaired, 2)
        self.assertEqual(by["all"]["runs"], 5)
        self.assertEqual(by["all"]["collisions"], [2, 2])

    def test_pools_files_of_several_scenarios(self):
        a2 = self.write("a2.json", report("t", [("m1", 0, True, 5.0, 0)]))
        b2 = self.write("b2.json", report("t", [("m1", 0, False, 6.0, 0)]))
        rows, _ = compare_ablations.compare(
            compare_ablations.load_runs([self.a, a2]),
            compare_ablations.load_runs([self.b, b2]))
        m1 = {r["method"]: r for r in rows}["m1"]
        self.assertEqual(m1["runs"], 5)
        self.assertEqual(m1["discordant"], [2, 1])

    def test_writes_markdown_and_json(self):
        md = self.run_script("--base", self.a, "--other", self.b,
                             "--base_name", "qr", "--other_name", "chol")
        self.assertEqual(md.returncode, 0, md.stderr)
        self.assertIn("qr / chol", md.stdout)
        self.assertIn("| m1 | 4 | 2 / 2 | 1 / 1 | 1.000 | 30 / 36 (1 runs) | 8 / 10 |",
                      md.stdout)
        self.assertIn("2 runs are on one side only", md.stdout)
        js = self.run_script("--base", self.a, "--other", self.b, "--format", "json")
        self.assertEqual(js.returncode, 0, js.stderr)
        self.assertEqual(json.loads(js.stdout)["unpaired"], 2)

    def test_pairs_two_named_methods_by_seed(self):
        # m1 of a against m2 of b: seeds 0 and 2 are in both.
        rows, unpaired = compare_ablations.compare(
            compare_ablations.load_runs([self.a], "m1", "m1 / m2"),
            compare_ablations.load_runs([self.b], "m2", "m1 / m2"))
        self.assertEqual([r["method"] for r in rows], ["m1 / m2", "all"])
        pair = rows[0]
        self.assertEqual(pair["runs"], 2)
        self.assertEqual(pair["collisions"], [1, 0])
        self.assertEqual(pair["discordant"], [1, 0])
        self.assertEqual(pair["mean_cost_clean"], [30.0, 9.0])
        self.assertEqual(pair["fallback_stages"], [5, 1])
        # Seeds 1 and 3 of a's m1 have no partner.
        self.assertEqual(unpaired, 2)
        md = self.run_script("--base", self.a, "--other", self.b,
                             "--base_method", "m1", "--other_method", "m2")
        self.assertEqual(md.returncode, 0, md.stderr)
        self.assertIn("| m1 / m2 | 2 | 1 / 0 | 1 / 0 | 1.000 | 30 / 9 (1 runs) | 5 / 1 |",
                      md.stdout)
        alone = self.run_script("--base", self.a, "--other", self.b,
                                "--base_method", "m1")
        self.assertEqual(alone.returncode, 2)
        self.assertIn("go together", alone.stderr)

    def test_rejects_a_run_in_two_files_of_one_side_and_missing_files(self):
        dup = self.run_script("--base", self.a, self.a, "--other", self.b)
        self.assertEqual(dup.returncode, 2)
        self.assertIn("another file", dup.stderr)
        missing = self.run_script("--base", self.a, "--other",
                                  os.path.join(self.dir.name, "none.json"))
        self.assertEqual(missing.returncode, 2)
        disjoint = self.write("c.json", report("other", [("m1", 0, False, 1.0, 0)]))
        none = self.run_script("--base", self.a, "--other", disjoint)
        self.assertEqual(none.returncode, 2)
        self.assertIn("no (method, seed, scenario) in both", none.stderr)


if __name__ == "__main__":
    unittest.main()
