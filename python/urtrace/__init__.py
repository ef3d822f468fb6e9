"""urtrace from Python: contour tracking for Universal Robots arms on MuJoCo.

The functions take the C++ library's names and return what its commands compute, nothing written
until asked (``result.write(dir)``)::

    import urtrace
    s = urtrace.load_scenario("paper-linear")       # a built-in, or a TOML file
    s.contour.duration_s = 3.0                      # checked as the file's value would be
    r = urtrace.track(s, controller="pdc")
    r.metrics.ec_max_m, r.log["ec_m"]                # summary.json's metrics; log.csv's columns
    ev = urtrace.Evaluator(s, fitness="iae")         # (S, D) gain vectors -> S fitness values

Errors are exceptions carrying the CLI's message: BadInputError (a ValueError) for bad input,
InfeasibleError for a request the robot cannot do; both are urtrace.Error, with ``field`` (the
setting) and ``exit_code`` (the CLI's). docs/python.md is the guide.
"""

import os
import tempfile
import time

from . import _urtrace as _c
from ._urtrace import (BadInputError, Error, Gains, InfeasibleError, Metrics, Progress,
                       builtin_scenarios, fk, ik, load_gains_file, log_columns, report)

__all__ = [
    "BadInputError", "Error", "Evaluator", "ExportResult", "Gains", "InfeasibleError", "Log", "Metrics",
    "PlanResult", "Progress", "Scenario", "TrackResult", "TuneResult", "VectorizedFitness",
    "builtin_scenarios", "export", "fk", "ik", "load_gains_file", "load_scenario", "log_columns",
    "parse_scenario", "plan", "report", "track", "tune",
]

# ---- scenarios ------------------------------------------------------------------------------

_RESERVED = ("set", "update", "save", "copy", "effective", "toml", "text", "source")


def _path(path):
    if isinstance(path, str):
        return tuple(path.split("."))
    return tuple(path)


class _Table:
    """One table of a scenario's TOML: its keys as attributes (or items); setting one edits the
    scenario, which is read again and checked."""

    __slots__ = ("_scenario", "_path")

    def __init__(self, scenario, path):
        object.__setattr__(self, "_scenario", scenario)
        object.__setattr__(self, "_path", path)

    def __getattr__(self, key):
        if key.startswith("_"):
            raise AttributeError(key)
        return self._scenario._get(self._path + (key,))

    def __setattr__(self, key, value):
        self._scenario.set(self._path + (key,), value)

    def __delattr__(self, key):
        self._scenario.set(self._path + (key,), None)

    __getitem__ = __getattr__
    __setitem__ = __setattr__
    __delitem__ = __delattr__

    def to_dict(self):
        """The table as nested dicts and lists (a copy)."""
        return self._scenario._lookup(self._path)

    # a copy of a table is its dict
    def __copy__(self):
        return self.to_dict()

    def __deepcopy__(self, memo):
        return self.to_dict()

    def __reduce__(self):
        return (dict, (self.to_dict(),))

    def keys(self):
        return self.to_dict().keys()

    def __iter__(self):
        return iter(self.to_dict())

    def __contains__(self, key):
        return key in self.to_dict()

    def __dir__(self):
        return list(self.to_dict())

    def __repr__(self):
        return "<scenario table [%s] %r>" % (".".join(self._path), self.to_dict())


class Scenario:
    """A scenario: its TOML tables and keys as attributes (``s.contour.radius_m``,
    ``s.gains.pdc.kp``, ``s.obstacles``), values as the file holds them. Setting one (or
    ``set("contour.radius_m", 0.1)``, ``update({...})`` for several at once) edits the TOML and
    reads it again: a value the reader refuses raises BadInputError naming ``[table].key`` and
    leaves the scenario as it was. ``effective`` holds every value a run computes with, defaults
    included. A key the TOML does not set raises AttributeError."""

    __slots__ = ("_s", "_doc")

    def __init__(self, native):
        object.__setattr__(self, "_s", native)
        object.__setattr__(self, "_doc", None)

    @property
    def name(self):
        """The scenario's name (its TOML's, else its file's stem); setting it edits the TOML."""
        return self._s.name

    # what is not a TOML key
    @property
    def source(self):
        """"built-in", or the path the scenario was read from."""
        return self._s.source

    @property
    def text(self):
        """The TOML text (after edits, as urtrace writes it)."""
        return self._s.text

    @property
    def effective(self):
        """Every value a run computes with, defaults included (to_json(Scenario))."""
        return self._s.effective()

    @property
    def toml(self):
        """The TOML document as nested dicts and lists (a copy)."""
        return self._s.document()

    def _document(self):
        if self._doc is None:
            object.__setattr__(self, "_doc", self._s.document())
        return self._doc

    def _lookup(self, path):
        import copy
        node = copy.deepcopy(self._document())
        for i, key in enumerate(path):
            if not isinstance(node, dict) or key not in node:
                raise AttributeError(
                    "%s is not set in scenario %r (its effective values: .effective)"
                    % (".".join(path[:i + 1]), self._s.name))
            node = node[key]
        return node

    def _get(self, path):
        value = self._lookup(path)
        return _Table(self, path) if isinstance(value, dict) else value

    def __getattr__(self, key):
        if key.startswith("_"):
            raise AttributeError(key)
        return self._get((key,))

    def __setattr__(self, key, value):
        if key in _RESERVED or key.startswith("_"):
            raise AttributeError("Scenario.%s cannot be set" % key)
        self.set((key,), value)

    def __delattr__(self, key):
        self.set((key,), None)

    __getitem__ = __getattr__
    __setitem__ = __setattr__

    def __dir__(self):
        return sorted(set(self._document()) | {"source", "text", "effective", "toml"})

    def set(self, path, value):
        """Sets the key at `path` ("contour.radius_m", or a tuple) to `value` (None removes it)."""
        if isinstance(value, _Table):
            value = value.to_dict()
        native = self._s.edit(list(_path(path)), value)
        object.__setattr__(self, "_s", native)
        object.__setattr__(self, "_doc", None)

    def update(self, changes):
        """Sets several keys at once, `changes` nested as the TOML (None removes a key): a
        contour's type and its fields together, say."""
        doc = self._s.document()

        def merge(into, new):
            for key, value in new.items():
                if isinstance(value, dict) and isinstance(into.get(key), dict):
                    merge(into[key], value)
                elif value is None:
                    into.pop(key, None)
                else:
                    into[key] = value

        merge(doc, changes)
        object.__setattr__(self, "_s", self._s.with_document(doc))
        object.__setattr__(self, "_doc", None)

    def copy(self):
        return Scenario(self._s)

    def save(self, path):
        """Writes the TOML to `path` (atomically) and makes it this scenario's source, so that a
        run of it names a file `urtrace export` can read."""
        path = os.fspath(path)
        directory = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(prefix=".urtrace-tmp-", dir=directory)
        try:
            with os.fdopen(fd, "w") as f:
                f.write(self._s.text)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
        object.__setattr__(self, "_s", _c._load_scenario(path))
        object.__setattr__(self, "_doc", None)

    def __reduce__(self):
        return (_scenario_from_text, (self._s.text, self._s.source, self._s.name))

    def __repr__(self):
        return "<urtrace.Scenario %r from %s>" % (self._s.name, self._s.source)


def _scenario_from_text(text, source, name=""):
    return Scenario(_c._scenario_from_text(text, source, name))


def load_scenario(name_or_path):
    """A built-in scenario by name (builtin_scenarios()), or a TOML file."""
    return Scenario(_c._load_scenario(os.fspath(name_or_path)))


def parse_scenario(text, source="<python>"):
    """A scenario from TOML text; `source` names it in messages (and a file's directory resolves
    its G-code file)."""
    return Scenario(_c._parse_scenario(text, source))


# ---- results --------------------------------------------------------------------------------

def _unit(name):
    for suffix, unit in (("_rad_s", "rad/s"), ("_rad", "rad"), ("_Nm", "N m"), ("_m", "m"),
                         ("_s", "s")):
        if name.endswith(suffix):
            return unit
    return ""


class Log:
    """A rollout's log, as log.csv holds it: ``log["ec_m"]`` a column (NumPy), ``log.array``
    every row, ``log.columns`` their names (each with its unit's suffix), ``log.units``."""

    def __init__(self, columns, matrix):
        self._columns = columns
        self.array = matrix
        self.columns = tuple(columns)
        self.units = {name: _unit(name) for name in self.columns}

    def __getitem__(self, name):
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError("no log column %r (the columns: %s)"
                           % (name, ", ".join(self.columns))) from None

    def __len__(self):
        return self.array.shape[0]

    def __repr__(self):
        return "<urtrace.Log %d rows x %d columns>" % self.array.shape


class _Result:
    def __init__(self, native):
        self._native = native
        self._log = None

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._native, name)

    @property
    def log(self):
        if self._log is None:
            self._log = Log(self._native.log_columns(), self._native.log_matrix())
        return self._log

    def write(self, directory):
        """Writes what the CLI's command writes (a run directory under its lock, each file
        atomically, summary.json last; an export's file and its summary); returns the path."""
        self._native.write(os.fspath(directory))
        return directory


class TrackResult(_Result):
    """What `urtrace track` computes: ``metrics`` (summary.json's), ``status``, ``detail``,
    ``gains``, ``summary`` (summary.json as a dict), ``log``; ``write(dir)``."""


class TuneResult(_Result):
    """What `urtrace tune` computes: ``gains``, ``best_f``, ``best_x``, ``history`` (history.csv's
    columns as NumPy arrays), ``metrics`` and ``log`` of the best gains' rollout, ``summary``,
    ``interrupted``, ``stop_reason``; ``write(dir)``."""

    @property
    def history(self):
        return self._native.history_columns()


class PlanResult(_Result):
    """What `urtrace plan` computes: ``points`` (N, 3), ``q`` (whole arm: N, 6), ``clearance_m``,
    ``status``, ``summary``; ``write(dir)``."""

    @property
    def log(self):
        raise AttributeError("a plan has no rollout log: its path is .points (and .q)")


# ---- commands -------------------------------------------------------------------------------

def _gains(gains):
    """(Gains or None, its source for the summary)."""
    if gains is None:
        return None, ""
    if isinstance(gains, Gains):
        return gains, "python"
    if isinstance(gains, dict):
        return Gains(gains["kp"], gains["kd"], gains["ki"]), "python"
    if isinstance(gains, (str, os.PathLike)):
        return load_gains_file(os.fspath(gains)), os.fspath(gains)
    raise BadInputError("gains: a Gains, a dict of kp, kd, ki, or a gains file's path, not a %s"
                        % type(gains).__name__)


def _native(scenario):
    if isinstance(scenario, Scenario):
        return scenario._s
    return load_scenario(scenario)._s


def track(scenario, controller=None, gains=None, *, ensemble=0, ensemble_seed=1, threads=1):
    """One rollout of the scenario's contour (`urtrace track`): `controller` "pdc" or "tdc"
    (default: the scenario's), `gains` a Gains, a dict or a gains file (default: the scenario's);
    `ensemble` K tracks K plants drawn from its [uncertainty] too (summary["ensemble"])."""
    g, source = _gains(gains)
    return TrackResult(_c._track(_native(scenario), controller, g, source, ensemble,
                                 ensemble_seed, threads))


def _algorithm_args(algorithm=None, np=None, generations=None, cr=None, f=None, seed=None,
                    threads=0, target_fitness=None, max_seconds=0, stall_generations=0,
                    stall_tolerance=1e-3, checkpoint=None, resume=False):
    a = _c._AlgorithmArgs()
    a.algorithm, a.np, a.generations, a.cr, a.f, a.seed = algorithm, np, generations, cr, f, seed
    a.threads, a.target_fitness, a.max_seconds = threads, target_fitness, max_seconds
    a.stall_generations, a.stall_tolerance = stall_generations, stall_tolerance
    a.checkpoint = None if checkpoint is None else os.fspath(checkpoint)
    a.resume = resume
    return a


def _gain_args(controller=None, fitness=None, params=None, bounds=None,
               include_scenario_gains=False, robust=None, ensemble=8, ensemble_seed=1,
               holdout=16, holdout_seed=None):
    g = _c._GainArgs()
    g.controller, g.fitness = controller, fitness
    g.params = None if params is None else list(params)
    g.bounds = None if bounds is None else (float(bounds[0]), float(bounds[1]))
    g.include_scenario_gains, g.robust = include_scenario_gains, robust
    g.ensemble, g.ensemble_seed, g.holdout, g.holdout_seed = ensemble, ensemble_seed, holdout, \
        holdout_seed
    return g


_GAIN_KEYS = ("controller", "fitness", "params", "bounds", "include_scenario_gains", "robust",
              "ensemble", "ensemble_seed", "holdout", "holdout_seed")


def _split(kwargs, keys):
    return {k: kwargs.pop(k) for k in keys if k in kwargs}


def tune(scenario, *, on_progress=None, **options):
    """Tunes the gains (`urtrace tune`, the one tuning driver): the options are the CLI's, in
    Python's spelling (algorithm, fitness, np, generations, cr, f, seed, controller, params,
    bounds=(lo, hi), threads, include_scenario_gains, robust="mean"|"p95"|"worst", ensemble,
    ensemble_seed, holdout, holdout_seed, target_fitness, max_seconds, stall_generations,
    stall_tolerance, checkpoint, resume); defaults the scenario's [tune]. `on_progress(p)` is
    called after every generation with a Progress; a true return stops the run there
    (``interrupted``), as does Ctrl-C (then KeyboardInterrupt)."""
    gain = _gain_args(**_split(options, _GAIN_KEYS))
    return TuneResult(_c._tune(_native(scenario), gain, _algorithm_args(**options), on_progress))


def plan(scenario, *, mode=None, tune=False, on_progress=None, **options):
    """A potential-field plan (`urtrace plan`): `mode` point, whole-arm or contour (default: the
    scenario's [plan]); `tune` tunes its intensities first (algorithm, np, generations, seed,
    threads, checkpoint, resume; `on_progress` as for tune())."""
    return PlanResult(_c._plan(_native(scenario), mode, tune, _algorithm_args(**options),
                               on_progress))


class ExportResult(_Result):
    """What `urtrace export` computes, checked and nothing written: ``content`` (the file's
    bytes), ``summary`` (FILE.summary.json as a dict), ``format``; ``write(out)`` writes both,
    atomically, as the CLI does."""

    @property
    def log(self):
        raise AttributeError("an export has no rollout log: its set-points are .content")


_TORQUE_KEYS = ("torque_clamp", "error_bound_rad")


def export(run, format, *, trajectory="desired", **settings):
    """A run directory's trajectory for a real UR robot (`urtrace export RUN --format F`):
    `format` urscript, ros-yaml, ros1-bag, mcap, csv or urscript-torque; `trajectory` desired or
    simulated; `settings` ExportSettings' fields by their names (speed_derating, payload_kg,
    payload_com_m, time_scale, lead_in_from_q, knot_tolerance_rad, program_name, topic, …) and,
    for urscript-torque, torque_clamp and error_bound_rad. The set-points are checked against
    the robot's limits first: a breach raises InfeasibleError naming time, joint and limit."""
    s, torque = _c.ExportSettings(), _c.TorqueProgramSettings()
    for key, value in settings.items():
        target = torque if key in _TORQUE_KEYS else s
        if key.startswith("_") or not hasattr(target, key):
            names = [n for n in dir(s) + list(_TORQUE_KEYS) if not n.startswith("_")]
            raise TypeError("export() got an unexpected setting %r (the settings: %s)"
                            % (key, ", ".join(sorted(names))))
        setattr(target, key, value)
    return ExportResult(_c._export(os.fspath(run), format, trajectory, s, torque))


# ---- the batch evaluator --------------------------------------------------------------------

# one evaluator per process for each pickled state (SciPy's workers). The process id is part of
# the key: a forked child inherits the parent's entries, whose worker threads did not survive the
# fork (they are never used, nor destroyed, there)
_evaluators = {}


class Evaluator:
    """The fitness `urtrace tune` minimises, for any optimiser: ``evaluate(X)`` of an (S, D)
    array of gain vectors returns their S fitness values, computed on urtrace's pool of
    `threads` workers (0: every core) with the GIL released; ``ev(x)`` of one vector its value.
    ``bounds`` (D pairs), ``names`` (kp1 … ki6), ``gains(x)``. For a robust problem
    (robust="mean"|"p95"|"worst", ensemble plants) the value is the ensemble's aggregate.
    ``vectorized`` is the adapter for SciPy's ``vectorized=True`` ((D, S) in). Picklable
    (SciPy's ``workers=``): a process builds each evaluator once."""

    def __init__(self, scenario, *, threads=0, **options):
        unknown = set(options) - set(_GAIN_KEYS)
        if unknown:
            raise TypeError("Evaluator() got unexpected options: %s" % ", ".join(sorted(unknown)))
        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario)
        # what it was made of, as it was: later edits of the scenario or the options change
        # neither this evaluator nor its pickled copies
        import copy
        scenario = scenario.copy()
        options = copy.deepcopy(options)
        self._state = (scenario, threads, options)
        self._native = _c._Evaluator(scenario._s, _gain_args(**options), threads)
        self.seconds = 0.0  # spent inside evaluate()

    def evaluate(self, X):
        t0 = time.perf_counter()
        values = self._native.evaluate(X)
        self.seconds += time.perf_counter() - t0
        return values

    def __call__(self, x):
        values = self.evaluate(x)
        return float(values[0]) if getattr(x, "ndim", len(_shape(x))) == 1 else values

    @property
    def vectorized(self):
        return VectorizedFitness(self)

    dimension = property(lambda self: self._native.dimension)
    bounds = property(lambda self: self._native.bounds)
    names = property(lambda self: self._native.names)
    threads = property(lambda self: self._native.threads)
    evaluations = property(lambda self: self._native.evaluations)
    fitness = property(lambda self: self._native.fitness)
    controller = property(lambda self: self._native.controller)

    def gains(self, x):
        return self._native.gains(x)

    def __reduce__(self):
        scenario, threads, options = self._state
        return (_restore_evaluator, (scenario, threads, options))


def _shape(x):
    shape = []
    while isinstance(x, (list, tuple)):
        shape.append(len(x))
        x = x[0] if x else None
    return shape


def _restore_evaluator(scenario, threads, options):
    key = (os.getpid(), scenario.text, scenario.source, threads, repr(sorted(options.items())))
    if key not in _evaluators:
        _evaluators[key] = Evaluator(scenario, threads=threads, **options)
    return _evaluators[key]


class VectorizedFitness:
    """SciPy's ``vectorized=True`` layout: (D, S) in, (S,) out."""

    def __init__(self, evaluator):
        self.evaluator = evaluator

    def __call__(self, X):
        import numpy
        X = numpy.asarray(X, dtype=float)
        if X.ndim == 1:
            X = X[:, None]
        return self.evaluator.evaluate(X.T)
