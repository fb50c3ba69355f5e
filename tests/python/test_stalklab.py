"""The Python module against the command line (ctest `python`; plain unittest, no pytest).

    PYTHONPATH=build/python STALKLAB_EXECUTABLE=build/stalklab /usr/bin/python3 tests/python/test_stalklab.py

Every run is on a tiny stalk (14 mm, particles of 0.35 mm): the whole file takes well under a minute.
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

import stalklab

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = stalklab.executable()
# A bending run of about a second; the same options for the module and the tool.
TINY_BEND = dict(length_mm=14, span_mm=10, stroke_mm=0.2, speed_mm_per_s=500, particle_radius_mm=0.35, threads=1)


def cli_arguments(options):
    return ["--%s=%s" % (k.replace("_", "-"), v) for k, v in options.items()]


def run_tool(args, **kw):
    return subprocess.run([TOOL] + args, capture_output=True, text=True, **kw)


def without_wall_time(d):
    if isinstance(d, dict):
        return {k: without_wall_time(v) for k, v in d.items() if k != "wall_s"}
    return d


class Protocols(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="stalklab-pytest-")
        cls.cli_out = os.path.join(cls.tmp.name, "cli_bend")
        r = run_tool(["bend"] + cli_arguments(TINY_BEND) + ["--out", cls.cli_out])
        assert r.returncode == 0, r.stdout + r.stderr
        with open(os.path.join(cls.cli_out, "summary.json")) as f:
            cls.cli_summary = json.load(f)
        cls.py_out = os.path.join(cls.tmp.name, "py_bend")
        cls.result = stalklab.bend(out=cls.py_out, quiet=True, **TINY_BEND)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_bend_summary_is_the_command_lines(self):
        s = self.result.summary
        self.assertEqual(s["F_max_N"], self.cli_summary["F_max_N"])
        self.assertEqual(s["sigma_c_Pa"], self.cli_summary["sigma_c_Pa"])
        self.assertEqual(s["state_hash"], self.cli_summary["state_hash"])
        self.assertEqual(s["steps"], self.cli_summary["steps"])
        # every key, every value but the wall time
        self.assertEqual(without_wall_time(s), without_wall_time(self.cli_summary))
        self.assertEqual(self.result["F_max_N"], s["F_max_N"])

    def test_the_run_folder_is_the_command_lines(self):
        self.assertEqual(self.result.out, self.py_out)
        for f in ("summary.json", "curve.csv", "breaks.csv", "options.json"):
            self.assertTrue(os.path.exists(os.path.join(self.py_out, f)), f)
        with open(os.path.join(self.py_out, "curve.csv")) as a, open(os.path.join(self.cli_out, "curve.csv")) as b:
            self.assertEqual(a.read(), b.read())

    def test_curve_has_the_csv_columns_and_lengths(self):
        with open(os.path.join(self.cli_out, "curve.csv")) as f:
            lines = f.read().splitlines()
        header = lines[0].split(",")
        self.assertEqual(list(self.result.curve), header)
        for name in header:
            a = self.result.curve[name]
            self.assertIsInstance(a, np.ndarray)
            self.assertEqual(a.shape, (len(lines) - 1,), name)
        force = np.array([float(l.split(",")[1]) for l in lines[1:]])
        np.testing.assert_array_equal(self.result.curve["force_N"], force)

    def test_unknown_keyword_names_it_and_the_valid_ones(self):
        with self.assertRaises(stalklab.OptionError) as e:
            stalklab.bend(particle_radius=0.35)
        self.assertIsInstance(e.exception, ValueError)
        msg = str(e.exception)
        self.assertIn("'particle_radius'", msg)
        self.assertIn("particle_radius_mm", msg)   # the suggestion and the list
        for valid in ("speed_mm_per_s", "span_mm", "stroke_mm", "torque_feedback", "out", "frames", "quiet"):
            self.assertIn(valid, msg)
        with self.assertRaises(stalklab.OptionError):
            stalklab.shear(span_mm=10)             # bend's, not shear's

    def test_bad_value_raises_the_command_lines_message(self):
        cli = run_tool(["bend", "--packing", "hexagonal"])
        self.assertNotEqual(cli.returncode, 0)
        with self.assertRaises(ValueError) as e:
            stalklab.bend(packing="hexagonal")
        self.assertTrue(str(e.exception))
        self.assertIn(str(e.exception), cli.stderr)
        with self.assertRaises(ValueError) as e:
            stalklab.bend(particle_radius_mm=-1)
        self.assertIn(str(e.exception), run_tool(["bend", "--particle-radius-mm=-1"]).stderr)
        # a check of the run's own (lab::BendSpec::validate), after parsing: the span longer than the stalk
        with tempfile.TemporaryDirectory() as d:
            cli = run_tool(["bend", "--length-mm", "14", "--span-mm", "20", "--stroke-mm", "0.2",
                            "--particle-radius-mm", "0.35", "--out", d])
        self.assertNotEqual(cli.returncode, 0)
        with self.assertRaises(ValueError) as e:
            stalklab.bend(length_mm=14, span_mm=20, stroke_mm=0.2, particle_radius_mm=0.35, quiet=True)
        self.assertIn("bend.span", str(e.exception))
        self.assertIn(str(e.exception), cli.stderr)

    def test_options_come_from_the_declarations(self):
        bend = {o.keyword: o for o in stalklab.options("bend")}
        self.assertEqual(bend["particle_radius_mm"].cli, "--particle-radius-mm")
        self.assertEqual(bend["out"].default, "out/bend")
        self.assertEqual(bend["full_stroke"].kind, "flag")
        help_text = run_tool(["bend", "--help"]).stdout
        for o in bend.values():
            self.assertIn(o.cli, help_text)
        self.assertIn("blade_speed_mm_per_s", {o.keyword for o in stalklab.options("pick")})
        self.assertIn("particle_radius_mm", stalklab.bend.__doc__)

    def test_runs_release_the_gil_and_without_out_keep_no_folder(self):
        import threading
        done = []
        t = threading.Thread(target=lambda: done.append(stalklab.bend(quiet=True, **TINY_BEND)))
        ticks = 0
        t.start()
        while t.is_alive():
            time.sleep(0.005)
            ticks += 1
        t.join()
        self.assertEqual(done[0].summary["state_hash"], self.cli_summary["state_hash"])
        self.assertIsNone(done[0].out)
        # the main thread ran throughout the run (not only at the hook's brief GIL takes, every 0.2 s)
        self.assertGreater(ticks, 20 * done[0].summary["wall_s"])

    def test_shear(self):
        r = stalklab.shear(length_mm=6, particle_radius_mm=0.35, stroke_mm=1, speed_mm_per_s=1000, threads=1,
                           quiet=True)
        self.assertGreater(r.summary["F_max_N"], 0.0)
        self.assertIn("pieces", r.curve)
        self.assertEqual(len(r.curve["travel_m"]), len(r.curve["force_N"]))

    def test_tensile(self):
        r = stalklab.tensile(length_mm=10, particle_radius_mm=0.35, bond_radius_mm=0.3, grip_mm=1.5, strain=0.001,
                             speed_mm_per_s=20, threads=1, quiet=True)
        self.assertEqual(r.summary["test"], "uniaxial_tension")
        self.assertGreater(r.summary["E_Pa"], 1e6)
        self.assertTrue(0.0 < r.summary["nu"] < 0.5)
        self.assertEqual(len(r.curve["stress_Pa"]), len(r.curve["gauge_strain"]))
        with self.assertRaises(ValueError):
            stalklab.tensile(strain=0.5)            # the command line's range: at most 0.05


class Sweeps(unittest.TestCase):
    def test_slurm_engine_dry_run(self):
        # The Slurm engine through the module: the job array script it would submit, with the tool as the task's
        # executable (a real cluster: tests/apps/test_slurm_cluster.cpp; the local engine: design_sweep.py below).
        with tempfile.TemporaryDirectory() as d:
            toml = os.path.join(d, "s.toml")
            with open(toml, "w") as f:
                f.write('protocol = "bend"\nmetrics = ["F_max_N"]\n[fixed]\nlength_mm = 14\nspan_mm = 10\n'
                        '[grid]\nstroke_mm = [0.1, 0.2]\n')
            child = ("import stalklab, sys\n"
                     "rows = stalklab.sweep(sys.argv[1], out=sys.argv[2], engine='slurm', dry_run=True, "
                     "partition='short', time='5:00', runs_per_task=2)\n"
                     "print('rows', len(rows), rows.report['runs'])\n")
            r = subprocess.run([sys.executable, "-c", child, toml, os.path.join(d, "out")], capture_output=True,
                               text=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("#SBATCH --partition=short", r.stdout)
            self.assertIn("#SBATCH --array=0-0", r.stdout)
            self.assertIn(TOOL, r.stdout)
            self.assertIn("rows 0 2", r.stdout)
            with self.assertRaises(ValueError) as e:
                stalklab.sweep(toml, out=os.path.join(d, "out"), engine="pbs")
            self.assertIn("--engine", str(e.exception))


class Stalks(unittest.TestCase):
    def test_load_and_build(self):
        f = stalklab.load_stalk()
        self.assertIn("particle_radius_mm", f.parameters)
        self.assertIsInstance(f.parameters["kn"], float)
        s = stalklab.build_stalk(length_mm=8, particle_radius_mm=0.4)
        self.assertEqual(s.positions.shape, (s.n_particles, 3))
        self.assertEqual(s.bonds.shape, (s.n_bonds, 2))
        self.assertEqual(s.radii.shape, (s.n_particles,))
        self.assertEqual(s.parameters["length_mm"], 8)
        self.assertEqual(s.stats["particles"], s.n_particles)
        self.assertLess(s.positions[:, 0].max(), 8e-3 + 1e-9)
        with tempfile.TemporaryDirectory() as d:
            # a file's parameters are the keywords that give its stalk
            mine = os.path.join(d, "mine.toml")
            with open(mine, "w") as fh:
                fh.write("[stalk]\nlength_mm = 7\nparticle_radius_mm = 0.45\nseed = 3\n"
                         "[bond]\nnormal_stiffness_N_per_m3 = 1.234567891e11\n")
            f = stalklab.load_stalk(mine)
            self.assertEqual(f.parameters["kn"], 1.234567891e11)
            self.assertEqual(f.parameters["seed"], 3)
            a = stalklab.build_stalk(f)
            b = stalklab.build_stalk(**f.parameters)
            np.testing.assert_array_equal(a.positions, b.positions)
            self.assertEqual(a.parameters, b.parameters)
            self.assertIn("mine.toml", a.source)
            bad = os.path.join(d, "bad.toml")
            with open(bad, "w") as fh:
                fh.write("[stalk]\ndiameter_mm = -3\n")
            with self.assertRaises(ValueError):
                stalklab.load_stalk(bad)

    @unittest.skipUnless(stalklab.rendering_available(), "rendering unavailable (built without OSMesa)")
    def test_frame_is_an_rgb_image_of_the_stalk(self):
        s = stalklab.build_stalk(length_mm=8, particle_radius_mm=0.4)
        img = stalklab.render_frame(s, width=320, height=180, camera="iso")
        self.assertEqual(img.shape, (180, 320, 3))
        self.assertEqual(img.dtype, np.uint8)
        background = img[0, 0]
        differs = np.any(img != background, axis=2).mean()
        self.assertGreater(differs, 0.02)          # the stalk covers part of the frame
        with self.assertRaises(ValueError) as e:
            stalklab.render_frame(s, camera="top")
        self.assertIn("--camera", str(e.exception))


class Interrupt(unittest.TestCase):
    def test_ctrl_c_raises_keyboard_interrupt(self):
        # A bend of many seconds (full stroke at a slow probe) in a child; SIGINT once its run is under way.
        child = (
            "import sys, time, stalklab\n"
            "print('start', flush=True)\n"
            "t0 = time.time()\n"
            "try:\n"
            "    stalklab.bend(length_mm=14, span_mm=10, stroke_mm=3, speed_mm_per_s=20, particle_radius_mm=0.35,\n"
            "                  full_stroke=True, threads=1, quiet=True)\n"
            "    print('finished', flush=True)\n"
            "except KeyboardInterrupt:\n"
            "    print('interrupted after %.1f s' % (time.time() - t0), flush=True)\n"
            "    r = stalklab.bend(length_mm=14, span_mm=10, stroke_mm=0.05, speed_mm_per_s=500,\n"
            "                      particle_radius_mm=0.35, threads=1, quiet=True)\n"
            "    print('usable', r.summary['status'], flush=True)\n")
        p = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=os.environ.copy())
        self.assertEqual(p.stdout.readline().strip(), "start")
        time.sleep(2.0)                            # building the stalk takes a fraction of it
        self.assertIsNone(p.poll(), "the long bend ended before the interrupt")
        t = time.time()
        p.send_signal(signal.SIGINT)
        line = p.stdout.readline()
        latency = time.time() - t
        out, err = p.communicate(timeout=30)
        self.assertTrue(line.startswith("interrupted"), line + out + err)
        # raised within a few seconds (the hook polls every 0.2 s of wall time)
        self.assertLess(latency, 3.0, line)
        self.assertIn("usable ok", out, err)       # and the module runs again afterwards


class Examples(unittest.TestCase):
    def run_example(self, name, *args):
        env = dict(os.environ, STALKLAB_TINY="1")
        t = time.time()
        r = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "python", name)] + list(args),
                           capture_output=True, text=True, env=env, timeout=120, cwd=ROOT)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r, time.time() - t

    def test_walkthrough(self):
        with tempfile.TemporaryDirectory() as d:
            r, _ = self.run_example("walkthrough.py", "--out", d)
            self.assertIn("F_max", r.stdout)
            self.assertIn("frame", r.stdout)
            self.assertIn("pick", r.stdout)

    def test_design_sweep(self):
        with tempfile.TemporaryDirectory() as d:
            r, _ = self.run_example("design_sweep.py", "--out", d)
            self.assertIn("main effects", r.stdout)
            self.assertIn("wedge_deg", r.stdout)
            self.assertIn("sliding_angle_deg", r.stdout)
            self.assertTrue(os.path.exists(os.path.join(d, "results.csv")))
            if stalklab.gnuplot_available():
                self.assertTrue(os.path.exists(os.path.join(d, "main_effects.png")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
