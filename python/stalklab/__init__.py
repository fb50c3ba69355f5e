"""StalkLab from Python: the command line's protocols, sweeps and frames as functions (docs/python.md).

    import stalklab
    r = stalklab.bend(particle_radius_mm=0.35, length_mm=14, span_mm=10, stroke_mm=0.2, speed_mm_per_s=500)
    r.summary["F_max_N"]          # summary.json, as `stalklab bend` writes it
    r.curve["force_N"]            # curve.csv, one numpy array per column

Every keyword of bend, shear, pick, compare, sweep, build_stalk and render_frame is an option of the command line
(`stalklab bend --help`) with its dashes turned into underscores, its unit in its name and its default; the
keywords are read from the command line's own declarations (stalklab.options("bend")), parsed and checked by the
same code, and the same command functions run. Errors are the command line's messages: OptionError (a ValueError)
for an unknown keyword, ValueError for a bad value, RuntimeError for a run that cannot go on. Runs release the GIL
and stop with KeyboardInterrupt on Ctrl-C.
"""

import csv
import difflib
import json
import os
import sys
import tempfile

import numpy as np

from . import _core

__all__ = ["bend", "shear", "tensile", "pick", "compare", "sweep", "load_stalk", "build_stalk", "render_frame", "plot",
           "read_csv", "options", "executable", "Result", "Rows", "Stalk", "StalkFile", "OptionError",
           "InstabilityError", "gnuplot_available", "rendering_available", "version"]

version = _core.version


class OptionError(ValueError, TypeError):
    """A keyword that is not an option of the command (or a value of the wrong kind for one)."""


class InstabilityError(RuntimeError):
    """The run went unstable (the command line's exit code 5); .summary is its summary.json (status "unstable")."""

    def __init__(self, message, summary):
        super().__init__(message)
        self.summary = summary


# ---- the commands' keywords, from their declarations ----

class Option:
    """One option of a command: its keyword, the command line's spelling, kind, default and help."""

    __slots__ = ("keyword", "name", "kind", "default", "help", "repeatable", "required")

    def __init__(self, name, kind, default, help, repeatable, required):
        self.name = name                      # "particle-radius-mm" (the command line's --particle-radius-mm)
        self.keyword = name.replace("-", "_")  # "particle_radius_mm"
        self.kind = kind                      # "option" | "flag" | "positional"
        self.default = default                # the command line's default, as its help shows it ("" for none)
        self.help = help
        self.repeatable = repeatable          # takes a list
        self.required = required

    @property
    def cli(self):
        return self.name if self.kind == "positional" else "--" + self.name

    def __repr__(self):
        return "Option(%s: %s%s)" % (self.keyword, self.cli, " = " + self.default if self.default else "")


_tables = {}
# The render command's options that shape one frame (its --out, --every, --vtk, --no-movie are for a whole run).
_FRAME_KEYWORDS = ("camera", "color_by", "cutaway", "width", "height")


def _table(command):
    if command not in _tables:
        table = {}
        for row in _core.option_table(command):
            o = Option(*row)
            if o.keyword not in table or table[o.keyword].kind == "positional":
                table[o.keyword] = o          # pick: the option --design rather than the positional design
        _tables[command] = table
    return _tables[command]


def options(command):
    """The options of `stalklab COMMAND` (bend, shear, pick, compare, sweep; stalk: build_stalk's; render: the
    render command's, of which render_frame takes camera, color_by, cutaway, width, height) as Option objects."""
    return list(_table(command).values())


def _text(keyword, value):
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)                    # the shortest text that reads back to the same number
    if isinstance(value, (str, os.PathLike)):
        return os.fspath(value)
    raise OptionError("%s: %r is no number, text or path" % (keyword, value))


def _unknown(function, keyword, valid):
    close = difflib.get_close_matches(keyword, valid, n=1)
    hint = " (did you mean %s?)" % close[0] if close else ""
    return OptionError("%s(): unknown keyword '%s'%s; valid keywords: %s"
                       % (function, keyword, hint, ", ".join(sorted(valid))))


def _arguments(command, function, kwargs, allowed=None, own=("quiet",)):
    """kwargs as the command line's arguments: --name=value (a flag: --name when True), positionals after --.
    `own`: the function's keywords of its own (taken out of kwargs already), named among the valid ones."""
    table = _table(command)
    valid = [k for k in table if allowed is None or k in allowed]
    args, positional = [], []
    for keyword, value in kwargs.items():
        o = table.get(keyword)
        if o is None or keyword not in valid:
            raise _unknown(function, keyword, valid + list(own))
        if value is None:
            continue
        if o.kind == "flag":
            if not isinstance(value, (bool, np.bool_)):
                raise OptionError("%s: a flag (%s) takes True or False, not %r" % (keyword, o.cli, value))
            if value:
                args.append(o.cli)
            continue
        many = isinstance(value, (list, tuple))
        if many and not o.repeatable:
            raise OptionError("%s: %s takes one value, not a list" % (keyword, o.cli))
        texts = [_text(keyword, v) for v in (value if many else [value])]
        if o.kind == "positional":
            positional += texts
        else:
            args += ["%s=%s" % (o.cli, t) for t in texts]
    return args + (["--"] + positional if positional else [])


def _flush():
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:
            pass


def executable():
    """The stalklab tool that sweep and compare run for each point: $STALKLAB_EXECUTABLE, else the one built with
    this module."""
    exe = os.path.abspath(os.environ.get("STALKLAB_EXECUTABLE") or _core.built_executable)
    if not os.access(exe, os.X_OK):
        raise RuntimeError("the stalklab tool %s is not there (build it: ninja -C build stalklab; or set "
                           "STALKLAB_EXECUTABLE)" % exe)
    return exe


# ---- results ----

def _column(texts):
    try:
        return np.array([int(t) for t in texts], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(t) for t in texts], dtype=np.float64)
    except ValueError:
        return np.array(texts, dtype=str)


def read_csv(path):
    """A CSV file as {column: numpy array} in the file's column order (integers, floats, or text)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {name: _column([r[k] if k < len(r) else "" for r in body]) for k, name in enumerate(header)}


def _cell(text):
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


class Rows(list):
    """The rows of a results.csv (sweep, compare) as dicts, numbers as numbers; .csv is the file, .out the folder,
    .report (sweep) the counts of runs."""

    def __init__(self, rows, csv_path=None, out=None, report=None):
        super().__init__(rows)
        self.csv = csv_path
        self.out = out
        self.report = report or {}

    @classmethod
    def read(cls, csv_path, out=None, report=None):
        rows = []
        if csv_path and os.path.exists(csv_path):
            with open(csv_path, newline="") as f:
                rows = [{k: _cell(v) for k, v in r.items()} for r in csv.DictReader(f)]
        return cls(rows, csv_path, out, report)


class Result:
    """One run of bend, shear or pick: .summary (its summary.json), .curve (its curve CSV: curve.csv for bend and
    shear, series.csv for pick, {column: numpy array}), .breaks (breaks.csv, likewise) and .out (the run folder,
    None when no out= was given: the files were written to a temporary folder and are gone)."""

    def __init__(self, command, summary, curve, breaks, out):
        self.command = command
        self.summary = summary
        self.curve = curve
        self.breaks = breaks
        self.out = out

    def __getitem__(self, key):
        return self.summary[key]

    def __repr__(self):
        keys = [k for k in ("F_max_N", "sigma_c_Pa", "E_Pa", "nu", "energy_J", "severed", "peak_cut_force_N")
                if k in self.summary]
        shown = ", ".join("%s=%r" % (k, self.summary[k]) for k in keys)
        return "<stalklab %s result%s%s>" % (self.command, ": " if shown else "", shown)


_CURVE_FILE = {"bend": "curve.csv", "shear": "curve.csv", "tensile": "curve.csv", "pick": "series.csv"}


def _run_protocol(command, kwargs):
    quiet = bool(kwargs.pop("quiet", False))
    out = kwargs.get("out")
    resume = kwargs.get("resume")
    if out is None and resume is None and (kwargs.get("frames") or kwargs.get("frame_every_mm")):
        raise OptionError("%s(): frames, snapshots and ParaView files go into the run folder: give out= as well"
                          % command)
    with tempfile.TemporaryDirectory(prefix="stalklab-%s-" % command) as tmp:
        kw = dict(kwargs)
        if out is None and resume is None:
            kw["out"] = os.path.join(tmp, command)     # resume: the run continues in its own folder
        folder = os.fspath(resume if resume is not None else kw["out"])
        args = _arguments(command, command, kw)
        _flush()
        code = _core.run(command, args, quiet, "")
        summary_path = os.path.join(folder, "summary.json")
        summary = None
        if os.path.exists(summary_path):
            with open(summary_path) as f:
                summary = json.load(f)
        if code == 5 and summary is not None:
            raise InstabilityError(summary.get("message", "the run went unstable"), summary)
        if code != 0 or summary is None:
            raise RuntimeError("stalklab %s: exit status %d%s" % (command, code,
                               "" if summary is not None else ", no " + summary_path))
        curve = read_csv(os.path.join(folder, _CURVE_FILE[command]))
        breaks_path = os.path.join(folder, "breaks.csv")
        breaks = read_csv(breaks_path) if os.path.exists(breaks_path) else {}
        return Result(command, summary, curve, breaks, folder if (out is not None or resume is not None) else None)


def bend(**options):
    """Three-point bending (`stalklab bend`). Keywords: the command's options (stalklab.options("bend")), e.g.
    particle_radius_mm, span_mm, stroke_mm, speed_mm_per_s, stalk (a stalk file or a StalkFile), threads, frames;
    out= writes the run folder the command line writes (else a temporary one); quiet=True silences its log.
    Returns a Result."""
    return _run_protocol("bend", _stalk_file_keyword(options))


def shear(**options):
    """The shear test (`stalklab shear`); keywords as bend's (stalklab.options("shear")), e.g. wedge_deg,
    blade_thickness_mm, speed_mm_per_s. Returns a Result (summary: F_max_N, energy_J, severed ...)."""
    return _run_protocol("shear", _stalk_file_keyword(options))


def tensile(**options):
    """Uniaxial tension of a 20 mm segment at small strain (`stalklab tensile`); keywords the command's options
    (stalklab.options("tensile")), e.g. strain, speed_mm_per_s, grip_mm, gauge_mm, and the stalk's. Returns a
    Result (summary: E_Pa, nu, E_fit_r2 ...; curve: stress, gauge and lateral strain)."""
    return _run_protocol("tensile", _stalk_file_keyword(options))


def pick(design=None, **options):
    """One cutter design in the picking pose (`stalklab pick [DESIGN]`): design is a design file (default: the
    bundled straight push blade); keywords the command's options (stalklab.options("pick")), e.g. quick,
    wedge_deg, sliding_angle_deg, blade_speed_mm_per_s, particle_radius_mm. Returns a Result (curve: series.csv)."""
    if design is not None:
        options["design"] = design
    return _run_protocol("pick", options)


def compare(designs=None, **options):
    """Designs side by side in the picking pose, ranked (`stalklab compare [DESIGN ...]`): designs is a list of
    design files (default: the bundled ones); keywords the command's (out, jobs, quick, frames). Each design runs
    as a process of the stalklab tool (executable()). Returns the rows of OUT/results.csv (Rows), in rank order."""
    quiet = bool(options.pop("quiet", False))
    if designs is not None:
        options["designs"] = [designs] if isinstance(designs, (str, os.PathLike)) else list(designs)
    args = _arguments("compare", "compare", options)
    out = os.fspath(options.get("out") or _table("compare")["out"].default)
    _flush()
    _core.run("compare", args, quiet, executable())
    return Rows.read(os.path.join(out, "results.csv"), out)


def sweep(file, **options):
    """A sweep file's runs (`stalklab sweep FILE`), each a process of the stalklab tool (executable()), on the
    engine="local" (jobs= at a time) or engine="slurm" (an sbatch job array; partition, time, mem, ...); keywords the
    command's (stalklab.options("sweep")). Returns the rows of OUT/results.csv (Rows; .report: runs, finished,
    failed, reused). Finished runs are reused, as the command line does: give another out= for fresh ones."""
    quiet = bool(options.pop("quiet", False))
    options["file"] = file
    args = _arguments("sweep", "sweep", options)
    _flush()
    report = _core.run("sweep", args, quiet, executable())
    out = os.path.dirname(report["results_csv"])
    return Rows.read(None if options.get("dry_run") else report["results_csv"], out, report)


# ---- stalks ----

def _values(values):
    """{option name: value} as {keyword: value}."""
    return {k.replace("-", "_"): v for k, v in values.items()}


class StalkFile:
    """A stalk parameter file as bend's stalk= reads it: .file, .source, .provenance ([calibration]) and
    .parameters, keyword -> value in the command line's units (diameter_mm, particle_radius_mm, kn ...): the
    keywords of bend, shear and build_stalk that give the same stalk."""

    def __init__(self, file, source, provenance, parameters):
        self.file = file
        self.source = source
        self.provenance = provenance
        self.parameters = parameters

    def __fspath__(self):
        if self.file is None:
            raise TypeError("the default stalk has no file of its own")
        return self.file

    def __repr__(self):
        return "<StalkFile %s>" % self.source


def load_stalk(file=None, torque_feedback="on"):
    """Reads a stalk parameter file (None: the default stalk, $STALKLAB_STALK or calibration/stalk.toml), with the
    bond set of torque_feedback "on" or "off". Errors name FILE:table.key (ValueError)."""
    if torque_feedback not in ("on", "off"):
        raise ValueError("torque_feedback: %r (valid: on, off)" % (torque_feedback,))
    d = _core.load_stalk("" if file is None else os.fspath(file), torque_feedback == "on")
    return StalkFile(None if file is None else os.fspath(file), d["source"], dict(d["provenance"]),
                     _values(d["parameters"]))


def _stalk_file_keyword(options):
    stalk = options.get("stalk")
    if isinstance(stalk, StalkFile):
        options["stalk"] = stalk.file        # None: the default stalk
    return options


class Stalk:
    """A built stalk (particles and bonds at formation): positions (N x 3) [m], radii (N) [m], groups (N) indices
    into group_names, bonds (M x 2) particle indices, stats (the builder's counts), parameters (keyword -> value,
    the command line's units), source (where its parameters came from)."""

    def __init__(self, core):
        self._core = core

    positions = property(lambda self: self._core.positions)
    radii = property(lambda self: self._core.radii)
    groups = property(lambda self: self._core.groups)
    group_names = property(lambda self: self._core.group_names)
    bonds = property(lambda self: self._core.bonds)
    stats = property(lambda self: dict(self._core.stats))
    source = property(lambda self: self._core.source)
    parameters = property(lambda self: _values(self._core.parameters))
    n_particles = property(lambda self: self._core.n_particles)
    n_bonds = property(lambda self: self._core.n_bonds)

    def __repr__(self):
        return "<Stalk %s>" % self.stats["description"]


def build_stalk(stalk=None, **options):
    """Builds a stalk as bend and shear build theirs: stalk is a parameter file or a StalkFile (default: the
    default stalk), keywords bend's stalk options (diameter_mm, length_mm, particle_radius_mm, packing, seed, ...)
    and torque_feedback ("on" | "off", the bond set). Returns a Stalk."""
    if stalk is not None:
        options["stalk"] = stalk.file if isinstance(stalk, StalkFile) else stalk
    args = _arguments("stalk", "build_stalk", options, own=())
    return Stalk(_core.build_stalk(args))


# ---- frames and plots ----

def rendering_available():
    """Whether frames can be rendered (built with OSMesa and a context could be made)."""
    return _core.rendering_available()


def render_frame(source, travel_mm=None, index=None, **options):
    """One frame as an (height, width, 3) uint8 RGB array. source: a Stalk (as built), a run folder written with
    frames= or frame_every_mm= (its snapshot nearest travel_mm of tool travel, or number index (negative: from the
    end), else the last), a Result of such a run, or a snapshot file (snapshots/snap_NNNN.bin). Keywords: the
    render command's camera (side | end | iso | follow), color_by (group | damage | stress | speed), cutaway,
    width and height [px]."""
    args = _arguments("render", "render_frame", options, allowed=_FRAME_KEYWORDS, own=("travel_mm", "index"))
    if isinstance(source, Stalk):
        return _core.render_stalk(source._core, args)
    if isinstance(source, Result):
        if source.out is None:
            raise ValueError("render_frame: the run kept no folder (run it with out= and frames=)")
        source = source.out
    path = os.fspath(source)
    if os.path.isdir(path):
        path = _core.pick_snapshot(path, travel_mm, index)
    elif travel_mm is not None or index is not None:
        raise ValueError("render_frame: travel_mm and index choose among a run folder's snapshots; %s is a file"
                         % path)
    return _core.render_snapshot_file(path, args)


def gnuplot_available():
    """Whether plot() can draw (gnuplot with the pngcairo terminal)."""
    return _core.gnuplot_available()


def plot(png, series, title="", x_label="", y_label="", width=1000, height=620, log_x=False, log_y=False,
         key="top left"):
    """A figure as PNG through the project's plotting (render/plot.h, gnuplot): series is a list of dicts with x,
    y, label and points (markers instead of a line), or of (label, x, y) tuples. Returns png; RuntimeError when
    gnuplot is missing or fails (gnuplot_available() tells beforehand), ValueError for bad series."""
    rows = []
    for s in series:
        if not isinstance(s, dict):
            label, x, y = s
            s = {"label": label, "x": x, "y": y}
        rows.append({"label": str(s.get("label", "")), "x": [float(v) for v in s["x"]],
                     "y": [float(v) for v in s["y"]], "points": bool(s.get("points", False))})
    written, message = _core.plot(os.fspath(png), title, x_label, y_label, rows, int(width), int(height),
                                  bool(log_x), bool(log_y), key)
    if not written:
        raise RuntimeError("plot %s: %s" % (os.fspath(png), message))
    return os.fspath(png)


# ---- the keywords in the functions' help ----

def _keyword_help(command, allowed=None):
    lines = []
    for o in options(command):
        if allowed is not None and o.keyword not in allowed:
            continue
        default = " (default %s)" % o.default if o.default else ""
        lines.append("    %s: %s%s" % (o.keyword, o.help, default))
    return "\n".join(lines)


def _document():
    for function, command, allowed in ((bend, "bend", None), (shear, "shear", None), (tensile, "tensile", None),
                                       (pick, "pick", None),
                                       (compare, "compare", None), (sweep, "sweep", None),
                                       (build_stalk, "stalk", None), (render_frame, "render", _FRAME_KEYWORDS)):
        try:
            function.__doc__ += "\n\n    Keywords (from `stalklab %s`'s declarations):\n%s" % (
                command if command not in ("stalk",) else "bend", _keyword_help(command, allowed))
        except Exception:           # a bad default stalk file: the options are still there at call time
            pass


_document()
