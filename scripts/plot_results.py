#!/usr/bin/python3
"""Figures from an ablation run: closed-loop snapshots, safety loss over time
and per-step compute time distributions.

Reads the JSON of `build/bench/ablation --format=json` (docs/ablation.md has
the schema) and the trajectory logs it wrote with --trajectories=DIR (JSON
lines per step, see core/src/closed_loop.cc), and writes into --out:

  snapshots.png    the paper's Fig. 3 style: road lines, ego and obstacle
                   boxes, the ego's predicted means (red), the obstacles'
                   predicted means and 2-sigma covariance ellipses (green),
                   one row per method, one column per chosen time
  safety_loss.png  true safety loss r^2 - ||p_ego - p_obs||^2 over time per
                   method (one line per seed), with the zero line
  stage_time.png   per-step controller time per method (box plot, log axis)

Usage (Debian's python3 with python3-matplotlib and python3-yaml):

  /usr/bin/python3 scripts/plot_results.py --ablation run.json \
      --trajectories logs/ --scenario core/scenarios/intersection_left_turn.yaml \
      --out figures/ [--methods dr-ut-mpc,cvar-mpc] [--times 8,12,16] [--seed 0]
"""

import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Ellipse, Polygon  # noqa: E402

try:
    import yaml
except ImportError:  # road lines are optional
    yaml = None

EGO_COLOR = "tab:blue"
OBSTACLE_COLOR = "0.35"
EGO_PREDICTION_COLOR = "red"
OBSTACLE_PREDICTION_COLOR = "green"


def log_name(method, seed):
    """The runner's file name: '/' in method names becomes '+'."""
    return "%s_seed%d.jsonl" % (method.replace("/", "+"), seed)


def read_log(path):
    steps = []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                steps.append(json.loads(line))
            except ValueError as e:
                sys.exit("%s:%d: not a JSON line (%s)" % (path, number, e))
    return steps


def read_scenario(path):
    """Road lines and the ego's body from the scenario YAML (if readable)."""
    info = {"lines": [], "ego_length": 4.69, "ego_width": 1.85, "name": ""}
    if not path:
        return info
    if yaml is None:
        print("python3-yaml is missing: no road lines", file=sys.stderr)
        return info
    with open(path) as f:
        doc = yaml.safe_load(f) or {}
    info["name"] = doc.get("name", "")
    info["lines"] = (doc.get("road") or {}).get("lines") or []
    ego = doc.get("ego") or {}
    info["ego_length"] = float(ego.get("length", info["ego_length"]))
    info["ego_width"] = float(ego.get("width", info["ego_width"]))
    return info


def box(x, y, phi, length, width, **kwargs):
    c, s = math.cos(phi), math.sin(phi)
    corners = []
    for dl, dw in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
        ax, ay = 0.5 * length * dl, 0.5 * width * dw
        corners.append((x + c * ax - s * ay, y + s * ax + c * ay))
    return Polygon(corners, closed=True, **kwargs)


def sigma_ellipse(mean, cov, n_sigma, **kwargs):
    """The n-sigma ellipse of a 2-D Gaussian, from [cxx, cxy, cyy]."""
    cxx, cxy, cyy = cov
    tr, det = cxx + cyy, cxx * cyy - cxy * cxy
    disc = math.sqrt(max(0.25 * tr * tr - det, 0.0))
    l1, l2 = 0.5 * tr + disc, max(0.5 * tr - disc, 0.0)
    if abs(cxy) > 1e-15:
        angle = math.degrees(math.atan2(l1 - cxx, cxy))
    else:
        angle = 0.0 if cxx >= cyy else 90.0
    return Ellipse(mean, 2 * n_sigma * math.sqrt(max(l1, 0.0)),
                   2 * n_sigma * math.sqrt(l2), angle=angle, **kwargs)


def set_view(ax, step, window):
    """Frames the ego, the obstacles and both predictions, at least
    `window` metres wide, at most three windows."""
    xs = [step["ego"][0]] + [o["state"][0] for o in step.get("obstacles", [])]
    ys = [step["ego"][1]] + [o["state"][1] for o in step.get("obstacles", [])]
    for p in step.get("predicted_ego", []):
        xs.append(p[0])
        ys.append(p[1])
    for po in step.get("predicted_obstacles", []):
        for m in po.get("means", []):
            xs.append(m[0])
            ys.append(m[1])
    ex, ey = step["ego"][0], step["ego"][1]
    lo_x = max(min(xs), ex - 1.5 * window) - 4.0
    hi_x = min(max(xs), ex + 1.5 * window) + 4.0
    lo_y = max(min(ys), ey - 1.5 * window) - 4.0
    hi_y = min(max(ys), ey + 1.5 * window) + 4.0
    span = max(hi_x - lo_x, hi_y - lo_y, window)
    cx, cy = 0.5 * (lo_x + hi_x), 0.5 * (lo_y + hi_y)
    ax.set_xlim(cx - 0.5 * span, cx + 0.5 * span)
    ax.set_ylim(cy - 0.5 * span, cy + 0.5 * span)


def step_at(log, time):
    return min(log, key=lambda s: abs(s["time"] - time))


def plot_snapshots(logs, methods, times, scenario, out, window):
    rows, cols = len(methods), len(times)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.6 * rows),
                             squeeze=False)
    for r, method in enumerate(methods):
        for c, t in enumerate(times):
            ax = axes[r][c]
            s = step_at(logs[method], t)
            ex, ey, ephi = s["ego"][0], s["ego"][1], s["ego"][2]
            for line in scenario["lines"]:
                xs = [p[0] for p in line]
                ys = [p[1] for p in line]
                ax.plot(xs, ys, color="0.6", lw=1.0, zorder=1)
            for o in s.get("obstacles", []):
                ox, oy, ophi = o["state"][0], o["state"][1], o["state"][2]
                ax.add_patch(box(ox, oy, ophi, o["length"], o["width"],
                                 fc="0.85", ec=OBSTACLE_COLOR, lw=1.2,
                                 zorder=3))
            ax.add_patch(box(ex, ey, ephi, scenario["ego_length"],
                             scenario["ego_width"], fc="lightsteelblue",
                             ec=EGO_COLOR, lw=1.2, zorder=3))
            for po in s.get("predicted_obstacles", []):
                means = po.get("means", [])
                for m, cov in zip(means, po.get("covariances", [])):
                    ax.add_patch(sigma_ellipse(m, cov, 2.0, fc="none",
                                               ec=OBSTACLE_PREDICTION_COLOR,
                                               lw=0.6, alpha=0.7, zorder=4))
                if means:
                    ax.plot([m[0] for m in means], [m[1] for m in means], ".",
                            color=OBSTACLE_PREDICTION_COLOR, ms=2.5, zorder=5)
            pred = s.get("predicted_ego", [])
            if pred:
                ax.plot([p[0] for p in pred], [p[1] for p in pred], ".-",
                        color=EGO_PREDICTION_COLOR, ms=2.5, lw=0.8, zorder=6)
            set_view(ax, s, window)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
            ax.set_title("%s, t = %.1f s" % (method, s["time"]), fontsize=8)
            if s.get("fallback"):
                ax.text(0.02, 0.02, "fallback", transform=ax.transAxes,
                        fontsize=7, color="darkred")
    fig.suptitle("Closed-loop snapshots%s\nego predicted means (red), "
                 "obstacle predicted means and 2-sigma ellipses (green)"
                 % (" (" + scenario["name"] + ")" if scenario["name"] else ""),
                 fontsize=9)
    fig.tight_layout()
    path = os.path.join(out, "snapshots.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_safety_loss(all_logs, methods, out, results, floor):
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, method in enumerate(methods):
        color = cycle[i % len(cycle)]
        for j, (seed, log) in enumerate(sorted(all_logs[method].items())):
            label = method if j == 0 else None
            res = results.get(method)
            if label and res is not None:
                label += " (%d/%d collided)" % (res.get("collisions", 0),
                                                res.get("runs", 0))
            ax.plot([s["time"] for s in log], [s["safety_loss"] for s in log],
                    color=color, lw=1.0, alpha=0.8, label=label)
    ax.axhline(0.0, color="black", lw=1.0, ls="--")
    # Far from the obstacle the loss is large and negative; the interesting
    # part is near zero.
    lowest = min(s["safety_loss"] for logs in all_logs.values()
                 for log in logs.values() for s in log)
    if floor is not None and lowest < floor:
        top = ax.get_ylim()[1]
        ax.set_ylim(floor, top)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("safety loss r^2 - ||p_ego - p_obs||^2 [m^2]")
    ax.set_title("True safety loss over time (> 0: inside the safety radius)",
                 fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(out, "safety_loss.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_stage_time(all_logs, methods, out):
    data = []
    for method in methods:
        times = [s["stage_time_ms"] for log in all_logs[method].values()
                 for s in log]
        # A log axis cannot show zeros (--no_timing runs).
        data.append([max(t, 1e-3) for t in times])
    fig, ax = plt.subplots(figsize=(1.6 * len(methods) + 2.5, 4.0))
    ax.boxplot(data, labels=methods, showfliers=True, whis=(5, 95),
               flierprops={"markersize": 2})
    ax.set_yscale("log")
    ax.set_ylabel("controller time per step [ms]")
    ax.set_title("Per-step compute time (whiskers: 5th-95th percentile)",
                 fontsize=9)
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right", fontsize=8)
    fig.tight_layout()
    path = os.path.join(out, "stage_time.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ablation", required=True, help="ablation JSON file")
    p.add_argument("--trajectories", required=True,
                   help="directory of the runner's --trajectories logs")
    p.add_argument("--scenario", default="",
                   help="scenario YAML (road lines, ego body)")
    p.add_argument("--out", required=True, help="directory for the PNGs")
    p.add_argument("--methods", default="",
                   help="comma-separated methods (default: all in the JSON)")
    p.add_argument("--times", default="",
                   help="snapshot times in seconds, comma-separated "
                        "(default: four spread over the run)")
    p.add_argument("--seed", type=int, default=None,
                   help="seed shown in the snapshots (default: the first)")
    p.add_argument("--window", type=float, default=20.0,
                   help="smallest width of a snapshot [m]")
    p.add_argument("--loss_floor", type=float, default=-100.0,
                   help="lower end of the safety-loss axis [m^2] (values "
                        "below are cut off); 'nan' for the full range")
    args = p.parse_args()
    if args.loss_floor != args.loss_floor:  # nan
        args.loss_floor = None

    with open(args.ablation) as f:
        ablation = json.load(f)
    results = {r["method"]: r for r in ablation.get("results", [])}
    seeds = ablation.get("seeds", [])
    methods = ([m for m in args.methods.split(",") if m] if args.methods
               else [r["method"] for r in ablation.get("results", [])])
    if not methods:
        sys.exit("%s: no methods in 'results'" % args.ablation)
    for m in methods:
        if m not in results:
            sys.exit("method '%s' is not in %s (has: %s)"
                     % (m, args.ablation, ", ".join(results)))
    if not seeds:
        sys.exit("%s: no 'seeds'" % args.ablation)

    all_logs = {}
    for m in methods:
        all_logs[m] = {}
        for seed in seeds:
            path = os.path.join(args.trajectories, log_name(m, seed))
            if os.path.exists(path):
                log = read_log(path)
                if log:
                    all_logs[m][seed] = log
        if not all_logs[m]:
            sys.exit("no trajectory log for method '%s' in %s (expected %s)"
                     % (m, args.trajectories, log_name(m, seeds[0])))

    seed = args.seed if args.seed is not None else seeds[0]
    shown = {}
    for m in methods:
        if seed not in all_logs[m]:
            sys.exit("no log of seed %d for method '%s'" % (seed, m))
        shown[m] = all_logs[m][seed]
    if args.times:
        try:
            times = [float(t) for t in args.times.split(",") if t]
        except ValueError:
            sys.exit("--times: '%s' is not a list of numbers" % args.times)
    else:
        end = min(log[-1]["time"] for log in shown.values())
        times = [end * f for f in (0.2, 0.4, 0.6, 0.8)]

    scenario = read_scenario(args.scenario)
    os.makedirs(args.out, exist_ok=True)
    for path in (plot_snapshots(shown, methods, times, scenario, args.out,
                                args.window),
                 plot_safety_loss(all_logs, methods, args.out, results,
                                  args.loss_floor),
                 plot_stage_time(all_logs, methods, args.out)):
        print(path)


if __name__ == "__main__":
    main()
