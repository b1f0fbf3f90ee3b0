"""Ahead-of-time compiled simulator kernels, so that a run never starts numba's compiler.

The kernels the simulator calls from Python are marked :func:`entry`. Once per version of the
sources (a key over every ``pcopt/fem/*.py`` file, the numba, numpy and Python versions and the
processor), :func:`build` compiles them with ``numba.pycc`` into an extension module in a cache
folder (``PCOPT_AOT_DIR``, default ``$XDG_CACHE_HOME/pcopt/aot`` or ``~/.cache/pcopt/aot``), in
a subprocess, written atomically (the ``.json`` argument table last). A call of an entry kernel
then runs the compiled module's function when its arguments have exactly the types it was
compiled for (the types numba would see: dtype, ndim, C order, writeable; bundles field by field)
and numba's JIT dispatcher otherwise, so the module changes no result (the same LLVM code for
the same processor) and a missing, stale or unloadable module only means today's JIT path.
``PCOPT_AOT=0`` in the environment turns the compiled module off. The CLI builds it on first
use (pcopt.cli.jit); nothing else does, so library use and study workers only load it.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

import numpy as np

from .lazy import real

SWITCH_ENV = "PCOPT_AOT"  # "0": never load the compiled module (numba's JIT only)
DIR_ENV = "PCOPT_AOT_DIR"
FORMAT = 1  # of the cache files; bump when their layout changes
KEEP = 8  # assumption: modules of other source versions kept in the cache folder (other checkouts, branches)
BUILD_TIMEOUT_S = 900.0  # assumption: a build takes 20 s quiet, under 2 min on a loaded 2-core machine
HERE = Path(__file__).resolve().parent

ENTRIES: dict[str, "Kernel"] = {}  # "module.function" (within pcopt.fem) -> its kernel


class Kernel:
    """A jitted entry kernel: called from Python it runs the compiled module's function when the
    arguments fit it, else the numba dispatcher; inside other kernels numba sees the dispatcher
    (``_numba_type_``). Other attributes (``signatures``, ``py_func``, ...) are the dispatcher's."""

    def __init__(self, dispatcher):
        self._dispatcher = dispatcher  # numba's, or pcopt.fem.lazy's stand-in for it
        self.name = f"{dispatcher.py_func.__module__.rsplit('.', 1)[-1]}.{dispatcher.py_func.__name__}"
        self.__doc__ = dispatcher.py_func.__doc__
        self.__wrapped__ = dispatcher.py_func
        ENTRIES[self.name] = self

    @property
    def dispatcher(self):
        """numba's dispatcher (imports numba)."""
        return real(self._dispatcher)

    @property
    def _numba_type_(self):
        from numba import types

        return types.Dispatcher(self.dispatcher)

    def __call__(self, *args, **kwargs):
        if kwargs:  # the compiled functions take their arguments by position
            return self.dispatcher(*args, **kwargs)
        if _RECORDING is not None:  # the build's probe run
            from numba import typeof

            _RECORDING.setdefault(self.name, []).append(tuple(typeof(a) for a in args))
        for compiled in _module().get(self.name, ()):
            if compiled.fits(args):
                return compiled.function(*args)
        return self.dispatcher(*args)

    def __getattr__(self, name):
        if name.startswith("__") or name == "_dispatcher":
            raise AttributeError(name)
        return getattr(self.dispatcher, name)

    def __repr__(self) -> str:
        return f"<pcopt.fem.aot.Kernel {self.name}>"


def entry(dispatcher) -> Kernel:
    """Decorator (above ``@njit``): a kernel the simulator calls from Python, compiled ahead of time."""
    return Kernel(dispatcher)


# ------------------------------------------------------------------ argument types
def spec_of(numba_type) -> list:
    """A JSON-able description of a numba argument type that :func:`fits` checks without numba.
    Raises TypeError for a type the compiled module does not take."""
    from numba import types
    from numba.np.numpy_support import as_dtype

    if isinstance(numba_type, types.Array) and numba_type.layout == "C" and numba_type.aligned:
        return ["array", np.dtype(as_dtype(numba_type.dtype)).str, numba_type.ndim, bool(numba_type.mutable)]
    if isinstance(numba_type, types.BaseNamedTuple):
        cls = numba_type.instance_class
        return ["tuple", f"{cls.__module__}:{cls.__qualname__}", [spec_of(t) for t in numba_type.types]]
    if isinstance(numba_type, types.Boolean):
        return ["bool"]
    if numba_type == types.int64:
        return ["int"]
    if numba_type == types.float64:
        return ["float"]
    raise TypeError(f"no ahead-of-time argument for numba type {numba_type}")


SCALARS = {"bool": (bool, np.bool_), "int": (int, np.int64), "float": (float, np.float64)}


def fits(value, spec) -> bool:
    """True if numba would type ``value`` as ``spec`` (:func:`spec_of`) says."""
    kind = spec[0]
    if kind == "array":
        return (type(value) is np.ndarray and value.ndim == spec[2] and value.dtype.str == spec[1]
                and value.flags.c_contiguous and value.flags.aligned and value.flags.writeable == spec[3])
    if kind == "tuple":
        return (type(value) is _class(spec[1]) and len(value) == len(spec[2])
                and all(fits(v, s) for v, s in zip(value, spec[2])))
    if kind == "int" and type(value) is bool:  # a bool is an int to Python, not to numba
        return False
    return type(value) in SCALARS[kind]


def _class(name: str):
    module, qualname = name.split(":")
    obj = sys.modules.get(module) or importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


class Compiled:
    """One function of the compiled module and the argument types it takes."""

    def __init__(self, function, specs: list):
        self.function, self.specs = function, specs

    def fits(self, args: tuple) -> bool:
        return len(args) == len(self.specs) and all(fits(a, s) for a, s in zip(args, self.specs))


# ------------------------------------------------------------------ the cache
def enabled() -> bool:
    return os.environ.get(SWITCH_ENV, "1").strip() != "0"


def cache_dir() -> Path:
    given = os.environ.get(DIR_ENV, "").strip()
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or str(Path.home() / ".cache")
    return Path(base) / "pcopt" / "aot"


def _processor() -> str:
    """What the code is compiled for: the machine and its CPU flags (Linux), so that a shared cache
    folder never hands a module to a processor without the instructions it uses."""
    flags = ""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line for line in f if line.startswith(("flags", "Features"))), "")
    except OSError:
        pass
    return f"{platform.machine()} {platform.processor()} {flags.strip()}"


def _numba_version() -> str:
    """Where numba is installed and its version file's size and time (without importing numba)."""
    spec = importlib.util.find_spec("numba")
    if spec is None or spec.origin is None:
        return "no numba"
    folder = Path(spec.origin).parent
    stamps = [(p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in (folder / "__init__.py", folder / "_version.py")
              if p.is_file()]
    return f"{folder} {stamps}"


def key() -> str:
    """sha256 of what the compiled code depends on: every kernel source file, the versions of
    numba, numpy and Python, the processor and this cache's format."""
    digest = hashlib.sha256(f"{FORMAT} {_numba_version()} {np.__version__} {sys.version} {_processor()}".encode())
    for path in sorted(HERE.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def module_name(k: str) -> str:
    return f"pcopt_kernels_{k[:24]}"


def paths(directory: Path | None = None, k: str | None = None) -> tuple[Path, Path]:
    """(extension module, argument table) of the sources' key in ``directory``."""
    directory = cache_dir() if directory is None else Path(directory)
    name = module_name(k or key())
    return directory / (name + EXTENSION_SUFFIXES[0]), directory / (name + ".json")


_LOADED: dict[str, list[Compiled]] | None = None
_RECORDING: dict[str, list] | None = None


def _module() -> dict[str, list[Compiled]]:
    global _LOADED
    if _LOADED is None:
        _LOADED = load() if enabled() else {}
    return _LOADED


def load(directory: Path | None = None) -> dict[str, list[Compiled]]:
    """The compiled functions for these sources (one per argument signature), by entry name; {}
    when none is built or it cannot be loaded (then every call goes to numba's JIT)."""
    try:
        so, table = paths(directory)
        if not table.is_file() or not so.is_file():
            return {}
        info = json.loads(table.read_text())
        if info["format"] != FORMAT:
            return {}
        spec = importlib.util.spec_from_file_location(info["module"], so)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return {name: [Compiled(getattr(module, e["symbol"]), e["args"]) for e in exports]
                for name, exports in info["entries"].items()}
    except Exception:  # noqa: BLE001 - a bad cache file only means the JIT path
        return {}


def reset(loaded: dict[str, list[Compiled]] | None = None) -> None:
    """Forget (or replace, for tests) the module the entry kernels use; the next call looks again."""
    global _LOADED
    _LOADED = loaded


def available() -> bool:
    """True if entry kernels run the compiled module (it is on, built and loaded)."""
    return bool(_module())


# ------------------------------------------------------------------ building
def failed(directory: Path | None = None) -> bool:
    """True if a build for these sources failed before (its reason is in the ``.failed`` file)."""
    return paths(directory)[1].with_suffix(".failed").is_file()


def build(directory: Path | None = None, *, entries: tuple[str, ...] | None = None,
          timeout: float = BUILD_TIMEOUT_S) -> str | None:
    """Compile the entry kernels (all, or the names ``entries``) into ``directory`` in a
    subprocess; returns None on success, else a one-line reason (also written to the ``.failed``
    file, so that later runs do not try again for these sources)."""
    directory = cache_dir() if directory is None else Path(directory)
    reason = _build(directory, entries, timeout)
    if reason is None:
        _prune(directory)
    else:
        try:
            directory.mkdir(parents=True, exist_ok=True)
            paths(directory)[1].with_suffix(".failed").write_text(reason + "\n")
        except OSError:
            pass
    reset()
    return reason


def _prune(directory: Path) -> None:
    """Remove all but the :data:`KEEP` newest modules (and their files) from the cache folder."""
    tables = sorted(directory.glob("pcopt_kernels_*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
    for table in tables[KEEP:]:
        for path in directory.glob(table.stem + ".*"):
            try:
                path.unlink()
            except OSError:
                pass


def missing_toolchain() -> str | None:
    """Why this machine cannot build the module (no C compiler, no setuptools), or None."""
    compiler = sysconfig.get_config_var("CC") or "cc"
    if shutil.which(compiler.split()[0]) is None:
        return f"no C compiler ({compiler.split()[0]!r} is not on PATH)"
    if importlib.util.find_spec("setuptools") is None:
        return "numba.pycc needs setuptools, which is not installed"
    return None


def unwritable(directory: Path) -> str | None:
    """Why the module cannot be written into ``directory`` (created if missing), or None."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"cannot create the cache folder {directory} ({exc.strerror or exc}; set {DIR_ENV} to a writable folder)"
    if not os.access(directory, os.W_OK | os.X_OK):
        return f"the cache folder {directory} is not writable (set {DIR_ENV} to a writable folder)"
    return None


def _build(directory: Path, entries: tuple[str, ...] | None, timeout: float) -> str | None:
    missing = unwritable(directory) or missing_toolchain()
    if missing is not None:
        return missing
    root = HERE.parent.parent  # the folder pcopt is imported from, for the subprocess
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), *filter(None, [os.environ.get("PYTHONPATH")])]))
    command = [sys.executable, "-m", "pcopt.fem.aot", str(directory), *(entries or ())]
    try:
        run = subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}"
    if run.returncode != 0:
        lines = [line for line in (run.stderr or run.stdout).splitlines() if line.strip()]
        last = lines[-1] if lines else f"exit code {run.returncode}"
        return last if len(last) <= 300 else last[:297] + "..."
    return None


def small_run() -> None:
    """A run of a 3-span EN 50318 line on a coarse mesh and time step: it calls every entry kernel
    (the CLI's warm-up of numba's JIT, the build's probe run)."""
    import dataclasses

    from ..model import Scenario, builtin_catenary, builtin_pantograph
    from ..simulator import simulate

    line = dataclasses.replace(builtin_catenary("en50318-2002"), n_spans=3)
    coarse = Scenario.at_kmh(200.0, dt=0.01, element_length=5.0, messenger_element_length=10.0, analysis_spans=(2, 2))
    simulate(line, builtin_pantograph("en50318-2002"), coarse)


def _probe_signatures() -> dict[str, list]:
    """The distinct argument types of every entry kernel's calls in :func:`small_run` (through
    numba's JIT, which loads or compiles its cache), by entry name."""
    global _RECORDING
    _RECORDING = {}
    try:
        small_run()
        return {name: list(dict.fromkeys(sigs)) for name, sigs in _RECORDING.items()}
    finally:
        _RECORDING = None


def _wrapper(kernel: Kernel, n_args: int):
    """A Python function of ``n_args`` arguments calling the kernel's dispatcher (trailing
    optional arguments left at their defaults), for pycc to export."""
    names = ", ".join(f"a{i}" for i in range(n_args))
    namespace = {"kernel": kernel.dispatcher}
    exec(f"def call({names}):\n    return kernel({names})\n", namespace)  # noqa: S102 - fixed source
    return namespace["call"]


def _compile_into(directory: Path, wanted: tuple[str, ...]) -> None:
    """The body of the build subprocess (``python -m pcopt.fem.aot DIR [ENTRY ...]``)."""
    import warnings

    from .. import simulator  # noqa: F401 - defines every entry kernel
    from ..fem import initial, response, static  # noqa: F401

    warnings.simplefilter("ignore")  # numba.pycc's pending-deprecation warning
    from numba import types
    from numba.core import codegen, typing
    from numba.pycc import CC

    # pycc compiles for a CPU model's full instruction set; compile for this processor's actual
    # features as the JIT does (a virtual machine may hide some of its model's instructions)
    codegen.AOTCPUCodegen._customize_tm_features = lambda self: self._get_host_cpu_features()
    k = key()
    so, table = paths(directory, k)
    os.environ[SWITCH_ENV] = "0"  # the probe run goes through numba's dispatchers (their overloads give the return types)
    reset()
    signatures = _probe_signatures()
    directory.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=directory))
    try:
        cc = CC(module_name(k))
        cc.output_dir = str(work)
        cc.target_cpu = "host"
        entries: dict[str, list] = {}
        for name in wanted or sorted(signatures):
            for i, signature in enumerate(signatures[name]):
                argtypes = [t for t in signature if not isinstance(t, types.Omitted)]
                try:
                    specs = [spec_of(t) for t in argtypes]
                except TypeError:  # left to the JIT
                    continue
                restype = next(cres.signature.return_type for sig, cres in ENTRIES[name].dispatcher.overloads.items()
                               if tuple(t for t in sig if not isinstance(t, types.Omitted)) == tuple(argtypes))
                symbol = f"{name.replace('.', '__')}__{i}"
                cc.export(symbol, typing.signature(restype, *argtypes))(_wrapper(ENTRIES[name], len(argtypes)))
                entries.setdefault(name, []).append({"symbol": symbol, "args": specs})
        if not entries:
            raise RuntimeError("the probe run called no entry kernel")
        cc.compile()
        os.replace(next(work.glob(module_name(k) + "*")), so)
        partial = work / "table.json"
        partial.write_text(json.dumps({"format": FORMAT, "key": k, "module": module_name(k), "entries": entries}))
        os.replace(partial, table)  # last: the module is complete
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":  # run as __main__: use the module the kernels registered with
    from pcopt.fem import aot

    aot._compile_into(Path(sys.argv[1]), tuple(sys.argv[2:]))
