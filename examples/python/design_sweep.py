#!/usr/bin/env python3
"""A design sweep from Python: wedge angle x sliding angle of an inclined push blade in the picking pose, the main
effects of each factor as a table and a plot (the project's plotting, gnuplot; no matplotlib).

    PYTHONPATH=build/python python3 examples/python/design_sweep.py --tiny --out out/py_design_sweep   # seconds
    PYTHONPATH=build/python python3 examples/python/design_sweep.py -j 4 --out out/py_design_sweep    # hours
    (STALKLAB_TINY=1 does the same as --tiny; --engine slurm runs the points as a Slurm job array)

The sweep is examples/sweeps/pick_wedge_sliding.toml's, written as a sweep file into OUT and run by stalklab.sweep,
each point a process of the stalklab tool; finished points are reused when it runs again with the same OUT.
"""

import argparse
import os

import stalklab

HERE = os.path.dirname(os.path.abspath(__file__))
DESIGN = os.path.join(HERE, "..", "sweeps", "designs", "inclined_push.toml")
METRICS = ["peak_cutting_force_N", "cutting_energy_J", "severed", "crush_zone_width_m", "broken_bonds"]


def sweep_file(tiny):
    levels = {"wedge_deg": [15, 40], "sliding_angle_deg": [0, 40]} if tiny else \
             {"wedge_deg": [15, 25, 40], "sliding_angle_deg": [0, 20, 40]}
    # Tiny: coarse particles (bonds scaled with them) and a fast blade, so that each point takes a second or two.
    fixed = {"design": os.path.abspath(DESIGN)}
    if tiny:
        fixed.update(particle_radius_mm=0.6, blade_speed_mm_per_s=1000)
    text = ['name = "wedge angle x sliding angle (inclined push blade)%s"' % (", tiny" if tiny else ""),
            'protocol = "pick"', "repeats = 1",
            "metrics = [%s]" % ", ".join('"%s"' % m for m in METRICS), "", "[fixed]"]
    text += ["%s = %s" % (k, '"%s"' % v if isinstance(v, str) else v) for k, v in fixed.items()]
    text += ["", "[grid]"] + ["%s = %s" % (k, v) for k, v in levels.items()]
    return "\n".join(text) + "\n", list(levels)


def mean(values):
    values = [float(v) for v in values if v is not None]
    return sum(values) / len(values) if values else float("nan")


def main_effects(rows, factors, metrics):
    """{factor: [(level, n, {metric: mean over the runs at that level})]} over the finished runs."""
    ok = [r for r in rows if r["status"] == "ok"]
    effects = {}
    for f in factors:
        levels = sorted({r[f] for r in ok})
        effects[f] = [(lv, len([r for r in ok if r[f] == lv]),
                       {m: mean(r[m] for r in ok if r[f] == lv) for m in metrics}) for lv in levels]
    return effects


def print_table(effects, metrics):
    head = "%-18s %7s %3s" % ("factor", "level", "n") + "".join(" %22s" % m for m in metrics)
    print(head)
    print("-" * len(head))
    for f, rows in effects.items():
        for level, n, means in rows:
            print("%-18s %7g %3d" % (f, level, n) + "".join(" %22.4g" % means[m] for m in metrics))
        span = {m: max(r[2][m] for r in rows) - min(r[2][m] for r in rows) for m in metrics}
        print("%-18s %7s %3s" % ("", "effect", "") + "".join(" %22.4g" % span[m] for m in metrics))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tiny", action="store_true", help="a 2 x 2 grid on a coarse stalk (seconds)")
    ap.add_argument("--out", default="out/py_design_sweep", help="the sweep's folder")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="points at a time (local engine)")
    ap.add_argument("--engine", default="local", choices=["local", "slurm"])
    args = ap.parse_args()
    tiny = args.tiny or os.environ.get("STALKLAB_TINY", "") not in ("", "0")

    os.makedirs(args.out, exist_ok=True)
    text, factors = sweep_file(tiny)
    toml = os.path.join(args.out, "design_sweep.toml")
    with open(toml, "w") as f:
        f.write(text)
    rows = stalklab.sweep(toml, out=args.out, jobs=args.jobs, engine=args.engine, quiet=True)
    rep = rows.report
    print("sweep: %d runs, %d finished (%d reused), %d failed; rows in %s"
          % (rep["runs"], rep["finished"], rep["reused"], rep["failed"], rows.csv))
    for r in rows:
        if r["status"] != "ok":
            print("  point %s failed: %s" % (r["point"], (r["error"] or "").splitlines()[0]))

    shown = ["peak_cutting_force_N", "cutting_energy_J", "severed"]
    effects = main_effects(rows, factors, shown)
    print("\nmain effects (mean over the runs at each level; effect: the largest minus the smallest mean):")
    print_table(effects, shown)

    # The main-effects plot: each factor's level means of the peak cutting force, the levels spread from the lowest
    # (0) to the highest (1) so that the two factors share one axis.
    series = []
    for f, lv_rows in effects.items():
        lo, hi = lv_rows[0][0], lv_rows[-1][0]
        series.append({"label": "%s (%g to %g)" % (f, lo, hi),
                       "x": [(lv - lo) / (hi - lo) if hi > lo else 0.0 for lv, _, _ in lv_rows],
                       "y": [m["peak_cutting_force_N"] for _, _, m in lv_rows]})
    png = os.path.join(args.out, "main_effects.png")
    if stalklab.gnuplot_available():
        stalklab.plot(png, series, title="main effects on the peak cutting force",
                      x_label="factor level (lowest 0 to highest 1)", y_label="peak cutting force [N]")
        print("\nplot: %s" % png)
    else:
        print("\nno plot: gnuplot is not installed (apt install gnuplot-nox)")


if __name__ == "__main__":
    main()
