"""The build cache of the integral model: build once, load in a fraction of a second.

:func:`build_or_load` returns the :class:`~symaero.integral.model.IntegralModel` of a model file
at a reference flight point, from the cache when an entry with the same key exists and checks,
else built (and saved). An entry is a folder ``<SYMAERO_CACHE>/<key>/`` with

* ``core.casadi.gz``, ``core_lag.casadi.gz``: the whole graph and the partitioned graph (lag and
  gust loads as an input); the model's ``function``, ``parametric`` and the partitioned
  integrator's functions are derived from them. Graphs are stored as gzip-compressed
  ``Function.serialize`` text (:func:`save_graph`; ``gunzip`` and ``casadi.Function.deserialize``
  read one by hand): ``Function.save``'s text is 10-14 times larger and loads slower;
* ``jac_lag.casadi.gz``: the partitioned integrator's W-matrix jacobian (AD of the inline graph at
  build time: through a loaded Function AD is several times slower);
* ``jac_linearisation.casadi.gz``: the whole graph's AD linearisation jacobian, added only if code
  asks for it (:meth:`~.model.IntegralModel.linearisation_jacobians`; ``symaero linearise`` uses the
  chain rule of :mod:`.chain_jacobians` instead, which stores nothing);
* ``constants.npz`` (compressed): the numpy constants the graph-free code needs (the RFA matrices
  of the lag system and the modes: :func:`.build_data.entry_arrays`);
* ``meta.json``: names (controls, outputs), versions, the key's ingredients;
* ``manifest.json``, written last: the key and the SHA-256 of every file.

Graphs are loaded on first use (:class:`LazyFunction`): trim, simulation and linearisation
of a hit never load the whole graph (:mod:`.still_air`, :mod:`.chain_jacobians`), which only the
field functions, the one-piece integrators and ``--parameters`` need.

The key is the SHA-256 of: the model file's bytes and those of every file it references
(``[integral].aero_database``, ``[structure].file`` and any other string of the model that
names an existing file beside it), the model's content (so an edited in-memory model is a
different key), the options, the flight point (reference speed, altitude, Mach number), the
mass case, the package version *and a digest of the package's source files* (a changed
symaero never reuses an old build), the numpy, scipy and casadi versions and
:data:`CACHE_FORMAT`. An entry whose manifest, key or file hashes do not check (stale,
truncated, corrupt, half-written by a killed process) is rebuilt, never trusted. Every file
is written atomically (:mod:`symaero.outputs`).

The lattice, structure, spline and monitor stations are rebuilt on load (deterministic; 0.3-0.4 s on
the generic transport, most of it the structure's Guyan reduction);
the linear UVLM object of a fresh build (``uvlm``) is not part of an entry and ``qs`` is ``None`` on a
loaded model (the graphs hold them; a loaded model gives no aero constants to other mass cases); the
VLM's quasi-steady unit solutions are kept in ``constants.npz`` (``qs_*``, a few hundred kB) for the
projected sensitivities (``stored_quasi_steady``, :func:`.projected.vlm_quasi_steady`).

Location: ``SYMAERO_CACHE``, else the platform's user cache folder (``$XDG_CACHE_HOME/symaero``
or ``~/.cache/symaero`` on Linux, ``~/Library/Caches/symaero`` on macOS,
``%LOCALAPPDATA%/symaero/Cache`` on Windows).
"""

from __future__ import annotations

import dataclasses
import gzip
import hashlib
import json
import os
import sys
import time
import zlib
from pathlib import Path
from typing import Any, Callable

import casadi as ca
import numpy as np
import scipy

from .. import __version__
from ..model.definition import Model
from ..outputs import savez_atomic, write_atomic, write_text_atomic
from . import body_aero, build_data
from .model import IntegralModel, IntegralOptions
from .quasi_steady import QuasiSteadyAero

#: bump when the entry layout changes
CACHE_FORMAT = 2
_JACOBIANS = ("linearisation", "lag")
#: a graph's file: ``Function.serialize`` text, gzip-compressed (``gunzip`` it and give the text to
#: ``casadi.Function.deserialize``): 10-14 times smaller than ``Function.save``'s file, and faster to load
GRAPH = ".casadi.gz"
_FILES = (f"core{GRAPH}", f"core_lag{GRAPH}", *(f"jac_{k}{GRAPH}" for k in _JACOBIANS), "constants.npz", "meta.json")
#: files an entry may lack: the whole graph's AD linearisation jacobian is built on first use
#: (LazyJacobians) and added then; ``symaero linearise`` does not use it (:mod:`.chain_jacobians`)
_OPTIONAL = (f"jac_linearisation{GRAPH}",)


def cache_folder() -> Path:
    """``SYMAERO_CACHE`` or the platform's user cache folder (module docstring)."""
    env = os.environ.get("SYMAERO_CACHE")
    if env:
        return Path(env).expanduser()
    if sys.platform == "win32":
        return Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local")) / "symaero" / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "symaero"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "symaero"


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_SOURCE_DIGEST: str | None = None


def source_digest() -> str:
    """SHA-256 of the package's Python sources (part of the key: code changes invalidate)."""
    global _SOURCE_DIGEST
    if _SOURCE_DIGEST is None:
        root = Path(__file__).resolve().parents[1]
        h = hashlib.sha256()
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
        _SOURCE_DIGEST = h.hexdigest()
    return _SOURCE_DIGEST


def referenced_files(model: Model, options: IntegralOptions) -> list[Path]:
    """The model file and every existing file it references (module docstring)."""
    out: list[Path] = []
    base = Path(model.path).resolve().parent if model.path else None
    if model.path and Path(model.path).is_file():
        out.append(Path(model.path).resolve())
    if options.aero_database:
        out.append(Path(options.aero_database).resolve())

    def scan(v: Any) -> None:
        if isinstance(v, dict):
            for x in v.values():
                scan(x)
        elif isinstance(v, (list, tuple)):
            for x in v:
                scan(x)
        elif isinstance(v, str) and v and base is not None and len(v) < 512:
            p = Path(v) if Path(v).is_absolute() else base / v
            if p.suffix and p.is_file():
                out.append(p.resolve())

    scan(model.extra)
    seen, unique = set(), []
    for p in out:
        if p not in seen and p.is_file():
            seen.add(p)
            unique.append(p)
    return unique


def _jsonable(o: Any) -> Any:
    if hasattr(o, "tolist"):
        return o.tolist()
    return str(o)


def cache_key(model: Model, speed: float, altitude: float, options: IntegralOptions, mach: float,
              mass_case: str = "") -> tuple[str, dict]:
    """``(key, ingredients)``: the SHA-256 hex key of a build and what went into it."""
    content = dataclasses.asdict(model)
    content.pop("path", None)
    ingredients = {
        "format": CACHE_FORMAT,
        "files": {str(p): _sha256_file(p) for p in referenced_files(model, options)},
        "model": hashlib.sha256(json.dumps(content, sort_keys=True, default=_jsonable).encode()).hexdigest(),
        "options": dataclasses.asdict(options),
        "flight_point": {"speed": float(speed), "altitude": float(altitude), "mach": float(mach)},
        "mass_case": mass_case,
        "versions": {"symaero": __version__, "symaero_source": source_digest(), "numpy": np.__version__,
                     "scipy": scipy.__version__, "casadi": ca.__version__,
                     "python": ".".join(map(str, sys.version_info[:2]))},
    }
    key = hashlib.sha256(json.dumps(ingredients, sort_keys=True, default=_jsonable).encode()).hexdigest()
    return key, ingredients


# -- saving and loading ---------------------------------------------------------------------------
def save_entry(im: IntegralModel, folder: Path, key: str, ingredients: dict) -> None:
    """Write the entry of ``im`` under ``folder`` (every file atomically, the manifest last)."""
    folder.mkdir(parents=True, exist_ok=True)
    man = folder / "manifest.json"
    if man.exists():
        man.unlink()  # an entry being rewritten is invalid until its new manifest exists
    save_graph(folder / f"core{GRAPH}", im.core)
    save_graph(folder / f"core_lag{GRAPH}", im.core_lag)
    for k in _JACOBIANS:
        if k in im.jacobians:  # built (the linearisation jacobian only once a command needed it)
            save_graph(folder / f"jac_{k}{GRAPH}", im.jacobians[k])
    arrays = build_data.entry_arrays(im.rfa, im.modal)
    arrays.update(body_aero.entry_arrays(im))  # disturbance inputs on body panels ([integral] bodies)
    if isinstance(im.qs, QuasiSteadyAero):  # the VLM unit solutions (projected sensitivities, .projected)
        arrays.update(im.qs.entry_arrays())
    savez_atomic(folder / "constants.npz", compressed=True, **arrays)  # (the reduced wake's E2G is zeros)
    meta = {"key": key, "ingredients": ingredients, "control_names": list(im.control_names),
            "output_names": im.outputs.names, **build_data.entry_names(im.rfa, im.modal),
            "wake_reduction": im.wake_reduction, "nA": im.nA}
    write_text_atomic(folder / "meta.json", json.dumps(meta, default=_jsonable))
    _write_manifest(folder, key)


def _write_manifest(folder: Path, key: str) -> None:
    manifest = {"key": key, "files": {n: _sha256_file(folder / n) for n in _FILES if (folder / n).exists()}}
    write_text_atomic(folder / "manifest.json", json.dumps(manifest))


def add_jacobian(folder: Path, key: str, name: str, f: ca.Function) -> None:
    """Add a jacobian graph built after the entry was written (LazyJacobians.on_build); a failure
    leaves the entry as it was (it stays valid without the file)."""
    try:
        if not _check_entry(folder, key):
            return
        save_graph(folder / f"jac_{name}{GRAPH}", f)
        _write_manifest(folder, key)
    except OSError:
        pass


def save_graph(path: Path, f) -> None:
    """Write a graph as gzip-compressed ``Function.serialize`` text (:data:`GRAPH`), atomically."""
    data = gzip.compress(f.serialize().encode(), compresslevel=1, mtime=0)
    write_atomic(path, lambda tmp: Path(tmp).write_bytes(data))


def load_graph(path: Path) -> ca.Function:
    """The graph of a :func:`save_graph` file."""
    return ca.Function.deserialize(zlib.decompress(Path(path).read_bytes(), 31).decode())


def _check_entry(folder: Path, key: str) -> bool:
    """The entry exists, is complete and its files are the ones its manifest names."""
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
        names = set(manifest.get("files", {}))
        if manifest.get("key") != key or not set(_FILES) - set(_OPTIONAL) <= names <= set(_FILES):
            return False
        return all(_sha256_file(folder / n) == h for n, h in manifest["files"].items())
    except (OSError, ValueError):
        return False


def load_entry(folder: Path, model: Model, speed: float, altitude: float, options: IntegralOptions,
               mach: float) -> IntegralModel:
    """The :class:`IntegralModel` of a checked entry (graphs loaded, light parts rebuilt)."""
    meta = json.loads((folder / "meta.json").read_text())
    with np.load(folder / "constants.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    rfa, modal = build_data.restore_constants(arrays, meta)
    im = IntegralModel.__new__(IntegralModel)
    im._build_flight_point(model, speed, altitude, options, mach)
    im._build_structural(model, lambda msg: None, modal=modal)
    body_aero.restore_entry(im, arrays)
    im.qs = None
    # the VLM data for code that works on them directly (:func:`.projected.vlm_quasi_steady`); ``qs`` stays
    # None: a loaded model holds no linear UVLM, so it gives no aero constants to other mass cases
    im.stored_quasi_steady = QuasiSteadyAero.from_entry(im.lattice, arrays)
    im.uvlm = None
    im._projection = None
    im.rfa = rfa
    im.wake_reduction = meta["wake_reduction"]
    from ..flight import atmosphere as isa

    im.dynamic_pressure = 0.5 * float(isa.isa(im.altitude).density) * im.speed**2
    im._build_layouts(meta["control_names"], meta["output_names"])
    if im.nA != int(meta["nA"]):
        raise ValueError("cache entry: lag-state count differs")
    im._set_functions(LazyFunction(folder / f"core{GRAPH}"), LazyFunction(folder / f"core_lag{GRAPH}"),
                      {k: LazyFunction(folder / f"jac_{k}{GRAPH}") for k in _JACOBIANS
                       if (folder / f"jac_{k}{GRAPH}").exists()})
    im.cache_entry = folder
    return im


class LazyFunction:
    """A saved ``casadi.Function`` loaded on its first call (the jacobian graphs are large and
    most commands need one of them at most; the file's hash was checked with the entry)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._f: ca.Function | None = None

    @property
    def function(self) -> ca.Function:
        if self._f is None:
            self._f = load_graph(self.path)
        return self._f

    def __call__(self, *args):
        return self.function(*args)

    def save(self, path: str) -> None:
        self.function.save(path)

    def __getattr__(self, name: str):  # the rest of the Function interface (n_in, buffer, map, ...)
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.function, name)


def build_or_load(model: Model, speed: float, altitude: float, options: IntegralOptions | None = None, *,
                  mach: float | None = None, mass_case: str = "", use_cache: bool = True,
                  progress: Callable[[str], None] | None = None, aero=None) -> IntegralModel:
    """The integral model of ``model`` built at the reference point (``speed``, ``altitude``),
    loaded from the cache when possible (module docstring).

    Call it once per worker of a sweep and vary the flight point through the state (trim at
    any speed and altitude: :func:`symaero.integral.linearise.trim_integral`); the Mach number
    is a build constant (``mach``, default ``speed / a(altitude)``): group a sweep's points by
    Mach number and pass it to share one build. ``mass_case`` names the mass case that
    ``model`` already carries (:func:`symaero.integral.mass_cases.apply_mass_case`; part of the
    key). ``use_cache = False`` (``--no-cache``) builds without reading or writing the cache.
    ``aero``: the aerodynamic constants of another mass case (a miss then skips the VLM/UVLM).

    Returns the model; ``im.cache_status`` is ``"hit"``, ``"miss"`` (built and saved) or
    ``"off"``, ``im.build_seconds`` the time this call took.
    """
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    options = options or IntegralOptions.from_model(model)
    if not use_cache:
        im = IntegralModel(model, speed, altitude, options, progress=progress, mach=mach, aero=aero)
        im.cache_status, im.build_seconds = "off", time.perf_counter() - t0
        return im
    from ..flight import atmosphere as isa

    m = float(speed) / float(isa.isa(float(altitude)).speed_of_sound) if mach is None else float(mach)
    key, ingredients = cache_key(model, speed, altitude, options, m, mass_case)
    folder = cache_folder() / key
    if _check_entry(folder, key):
        try:
            im = load_entry(folder, model, speed, altitude, options, m)
            im.jacobians.on_build = lambda name, f: add_jacobian(folder, key, name, f)
            im.cache_status, im.build_seconds = "hit", time.perf_counter() - t0
            say(f"integral model from the cache ({im.build_seconds:.2f} s): {folder}")
            return im
        except Exception as exc:  # a corrupt entry that passed the hashes (e.g. another casadi build): rebuild
            say(f"cache entry {folder} unusable ({type(exc).__name__}: {exc}); rebuilding")
    im = IntegralModel(model, speed, altitude, options, progress=progress, mach=m, aero=aero)
    try:
        save_entry(im, folder, key, ingredients)
        im.jacobians.on_build = lambda name, f: add_jacobian(folder, key, name, f)
        say(f"integral model saved to the cache: {folder}")
    except OSError as exc:  # a read-only or full cache folder must not fail the analysis
        say(f"integral model not cached ({exc})")
    im.cache_status, im.build_seconds = "miss", time.perf_counter() - t0
    return im


__all__ = ["CACHE_FORMAT", "build_or_load", "cache_folder", "cache_key", "referenced_files", "source_digest",
           "save_entry", "load_entry"]
