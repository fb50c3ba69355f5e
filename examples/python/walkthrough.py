#!/usr/bin/env python3
"""A walkthrough of StalkLab from Python (no notebook): the stalk, a bending test, a shear test, a frame, a pick.

    PYTHONPATH=build/python python3 examples/python/walkthrough.py            # the default stalk: minutes
    PYTHONPATH=build/python python3 examples/python/walkthrough.py --tiny     # a tiny stalk: seconds
    (STALKLAB_TINY=1 does the same as --tiny; --out DIR keeps the run folders, default: a temporary folder)

Every keyword is an option of the command line with its dashes turned into underscores (`stalklab bend --help`),
and the results are what the command line writes (summary.json, curve.csv): docs/python.md.
"""

import argparse
import os
import tempfile

import numpy as np

import stalklab


def write_ppm(path, img):
    """An (h, w, 3) uint8 array as a binary PPM (any image viewer reads it; no imaging library needed)."""
    with open(path, "wb") as f:
        f.write(b"P6\n%d %d\n255\n" % (img.shape[1], img.shape[0]))
        f.write(np.ascontiguousarray(img).tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tiny", action="store_true", help="a tiny stalk and short strokes (seconds)")
    ap.add_argument("--out", help="folder for the run folders (default: a temporary one)")
    args = ap.parse_args()
    tiny = args.tiny or os.environ.get("STALKLAB_TINY", "") not in ("", "0")
    tmp = None
    if args.out is None:
        tmp = tempfile.TemporaryDirectory(prefix="stalklab-walkthrough-")
        args.out = tmp.name
    os.makedirs(args.out, exist_ok=True)

    # 1. The stalk: the default parameter file (calibration/stalk.toml) and a stalk built from it.
    f = stalklab.load_stalk()
    p = f.parameters
    print("stalk parameters: %s" % f.source)
    print("  D %s mm, L %s mm, particles of %s mm, %s packing; bonds k_n %.4g N/m^3, sigma_max %.4g Pa"
          % (p["diameter_mm"], p["length_mm"], p["particle_radius_mm"], p["packing"], p["kn"], p["sigma_max"]))
    stalk = dict(length_mm=14, particle_radius_mm=0.35) if tiny else {}
    one = dict(threads=1) if tiny else {}     # a stalk of a few hundred particles gains nothing from more threads
    s = stalklab.build_stalk(**stalk)
    x = s.positions[:, 0]
    print("built: %s; %d particles from x = %.2f to %.2f mm, mean radius %.3f mm"
          % (s.stats["description"], s.n_particles, 1e3 * x.min(), 1e3 * x.max(), 1e3 * s.radii.mean()))

    # 2. Three-point bending, with two frames into its run folder.
    bend_options = dict(span_mm=10, stroke_mm=0.4, speed_mm_per_s=500) if tiny else {}
    bend_dir = os.path.join(args.out, "bend")
    r = stalklab.bend(out=bend_dir, frames=2, quiet=True, **stalk, **bend_options, **one)
    c = r.curve
    k = int(np.argmax(c["force_N"]))
    print("bend: F_max %.3f N (%s peak) at %.3f mm, sigma_c %.3f MPa; %d curve points, the raw curve peaks at "
          "%.3f N at %.3f mm; %d bonds broken; %s"
          % (r.summary["F_max_N"], r.summary["peak"], 1e3 * r.summary["deflection_at_F_max_m"],
             1e-6 * r.summary["sigma_c_Pa"], len(c["force_N"]), c["force_N"][k], 1e3 * c["deflection_m"][k],
             r.summary["broken_bonds"], bend_dir))

    # 3. The shear test (the P/MORS blade).
    shear_options = dict(length_mm=6, particle_radius_mm=0.35, stroke_mm=4.5, speed_mm_per_s=1000) if tiny else {}
    r = stalklab.shear(quiet=True, **shear_options, **one)
    print("shear: F_max %.3f N, energy %.3f mJ, %s; the curve's last row has %d pieces"
          % (r.summary["F_max_N"], 1e3 * r.summary["energy_J"], "severed" if r.summary["severed"] else "not severed",
             r.curve["pieces"][-1]))

    # 4. A frame: the bending run's last snapshot coloured by damage, and the built stalk end-on.
    if stalklab.rendering_available():
        img = stalklab.render_frame(bend_dir, color_by="damage", width=640, height=360)
        write_ppm(os.path.join(args.out, "bend_frame.ppm"), img)
        end = stalklab.render_frame(s, camera="end", width=320, height=180)
        print("frame: %s %s array (the stalk covers %.0f %% of it), %s; end-on view %s"
              % (img.shape, img.dtype, 100 * np.any(img != img[0, 0], axis=2).mean(),
                 os.path.join(args.out, "bend_frame.ppm"), end.shape))
    else:
        print("frame: no rendering here (%s)" % stalklab._core.rendering_unavailable_reason())

    # 5. One cutter design in the picking pose: the bundled straight push blade.
    pick_options = dict(particle_radius_mm=0.6, blade_speed_mm_per_s=1000) if tiny else dict(quick=True)
    r = stalklab.pick(quiet=True, **pick_options, **one)
    sm = r.summary
    print("pick %s: %s, peak cutting force %.3f N, cutting energy %.3f mJ, fruit %s; %d samples in series.csv"
          % (sm["design"], "severed" if sm["severed"] else "NOT severed", sm["peak_cutting_force_N"],
             1e3 * sm["cutting_energy_J"], {True: "held", False: "dropped", None: "-"}[sm["fruit_held"]],
             len(r.curve["time_s"])))
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
