"""The numba decorator presets of polyworld, and an on-disk cache that cannot go stale.

Every kernel of the package is compiled through :func:`kernel`; no module calls
``numba.njit`` itself.  Two things live here so that they live in one place:

**Presets.** The flags a kernel may need, each with its meaning:

``inline=True``
    numba inlines the function into its callers at the IR level (small helpers of hot
    loops: a support search, a placement).
``numpy_errors=True``
    numba's ``error_model="numpy"``: a float division by zero gives ``inf``/``nan``
    instead of raising, so the loop carries no exception checks.  Use it only where
    every division is guarded or its ``inf`` is harmless.
``nogil=True``
    the kernel releases Python's GIL while it runs, so that several Python threads run
    it at once (:mod:`polyworld._team`).
``allocates=False``
    the kernel creates no array, list or other reference-counted object (it only reads
    and writes arrays it is given), so it is compiled without numba's reference
    counting (the private option ``_nrt=False``, tested on the numba versions that
    ``pyproject.toml`` admits; ``tests/test_numba.py`` guards it).  A
    batched kernel that passes bundles of arrays to a callee on every iteration
    needs it most: with reference counting each call increments and decrements the
    count of every array of the bundles, atomically, on counts the threads share.

No kernel uses numba's ``parallel=True``: the batched kernels run on polyworld's own
threads (:mod:`polyworld._team`, which says why).  :func:`bound` binds a kernel to the arguments
an environment calls it with on every step, skipping numba's typing of them per call.
:func:`_prefetch`, a cache hint that kernels may call, changes no value;
:func:`_fetch_add`, an atomic increment, lets the threads of :mod:`polyworld._team` share out work.

**The cache.** numba's own on-disk cache checks only the file that defines a kernel:
an edit to ``constants.py`` (module globals are compile-time constants) or to a
kernel of another module that this one calls or inlines leaves old machine code
running.  Every polyworld kernel is therefore cached under a stamp that is a hash of
*all* the package's source files (``polyworld`` and ``polyworld.envs``): any edit to
any of them recompiles everything on next use, and nothing stale is ever loaded.

Where the cache lives, first match wins:

1. ``$POLYWORLD_CACHE_DIR`` if set;
2. ``$NUMBA_CACHE_DIR`` if set (numba's own setting);
3. ``__pycache__`` beside each source file, when that directory is writable (a
   checkout, an editable install);
4. the user's cache directory (``~/.cache/polyworld/numba`` on Linux) otherwise, e.g.
   for a wheel installed into a read-only site-packages.

:func:`clear_cache` deletes every cached kernel of the package from all of them.

**The shipped cache.** A wheel carries the kernels of everyday use already compiled,
in ``polyworld/_cache/`` (``python -m polyworld.warmup --portable DIR`` writes them; the
wheel's build runs it, see ``setup.py``).  They are compiled for CPU levels rather than
for one CPU (numba's ``NUMBA_CPU_NAME``, :data:`PORTABLE_CPUS`): on x86-64 for
``x86-64-v3`` (AVX2, FMA) and for ``generic`` (the baseline, no AVX), so they run on
any machine of the wheel's platform.  numba's index keys every entry by the CPU's name
and features (``CPUCodegen.magic_tuple``), so a process that compiles for its own CPU
never finds a shipped entry by itself: when a kernel is in none of the places above,
the cache of each polyworld kernel (:class:`_ShippedFallbackCache`) looks it up in the
shipped folder under the key of the best level this CPU runs, stamped and versioned
like the others (the same sources, the same numba, the same Python).  Compiled code in
the places above always comes first: ``python -m polyworld.warmup`` compiles native
code there, and from then on the shipped kernels are not read.
``POLYWORLD_SHIPPED_CACHE=0`` ignores them.

**First use.** The first compilation in a process prints one line on stderr (what
compiles, about how long it takes, that it happens once, where the cache lives), so that
a cold start is never a silent minute; :func:`quiet_compiles` turns it off.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
import threading
from pathlib import Path

import numba
from llvmlite import ir
from numba.core import caching
from numba.core import event as nbevent
from numba.core import types as nbtypes
from numba.core.dispatcher import Dispatcher
from numba.extending import intrinsic

__all__ = ["kernel", "bound", "clear_cache", "cache_dirs", "source_stamp", "shipped_dir", "cache_location",
           "quiet_compiles"]  # fmt: skip

#: numba versions whose private ``_nrt`` option polyworld was tested with; the bound in
#: ``pyproject.toml`` is the same.
TESTED_NUMBA = ((0, 68), (0, 69))


def _numba_version() -> tuple[int, int]:
    major, minor = numba.__version__.split(".")[:2]
    return int(major), int(minor)


def _flags(inline: bool, numpy_errors: bool, allocates: bool, nogil: bool) -> dict:
    flags: dict = {"cache": True}
    if inline:
        flags["inline"] = "always"
    if nogil:
        flags["nogil"] = True
    if numpy_errors:
        flags["error_model"] = "numpy"
    if not allocates:
        lo, hi = TESTED_NUMBA
        if not lo <= _numba_version() < hi:  # pragma: no cover - guarded by pyproject's bound
            raise RuntimeError(
                f"numba {numba.__version__} is outside the range polyworld is tested with "
                f"(>= {lo[0]}.{lo[1]}, < {hi[0]}.{hi[1]}): its kernels compiled without "
                "reference counting rely on a private numba option; install a tested numba "
                "(pip install -c constraints.txt -e .)"
            )
        flags["_nrt"] = False
    return flags


def kernel(func=None, /, *, inline: bool = False, numpy_errors: bool = False, allocates: bool = True,
           nogil: bool = False):
    """Compile ``func`` with numba under polyworld's cache (see the module docstring).

    Use as ``@kernel`` or ``@kernel(inline=True)`` and so on.
    """
    _install_locator()
    flags = _flags(inline, numpy_errors, allocates, nogil)
    if func is None:
        return functools.partial(_jit, flags)
    return _jit(flags, func)


def _jit(flags: dict, func):
    """``numba.njit(**flags)(func)``, its cache replaced by one that also reads the shipped kernels."""
    dispatcher = numba.njit(**flags)(func)
    cache = getattr(dispatcher, "_cache", None)
    if isinstance(cache, caching.FunctionCache) and isinstance(cache._impl.locator, _StampedLocator):
        dispatcher._cache = _ShippedFallbackCache(func)
    return dispatcher


def bound(dispatcher, args: tuple):
    """A function of no argument that runs ``dispatcher(*args)``, these very objects, without numba's typing per call.

    On every call numba's dispatcher types each argument to pick the compiled overload:
    about 0.1 us per array inside a tuple (a step of a Navigate environment passes
    some twenty arrays in its two bundles, about 1.7 us of typing against a few us of
    work).  Here the overload for the types of ``args`` is compiled, or loaded from the
    cache, once (``Dispatcher.compile``, numba's public API, returns its entry point),
    and the returned function calls that entry point with ``args``.

    The entry point does not check the types again: an array of another dtype or rank
    would be read as if it had the bound one.  Hence the arguments are bound here and
    never passed per call; the arrays may change in place, and whoever replaces one of
    the objects binds again.

    Examples
    --------
    >>> import numpy as np
    >>> @numba.njit
    ... def _total(a, pair):
    ...     return a.sum() + pair[0].sum() + pair[1]
    >>> a = np.ones(3)
    >>> run = bound(_total, (a, (np.ones(2), 1.5)))
    >>> a[0] = 10.0  # in place: seen by the bound call
    >>> float(run())
    15.5
    """
    if not isinstance(dispatcher, Dispatcher):  # NUMBA_DISABLE_JIT: a plain Python function
        return functools.partial(dispatcher, *args)
    entry = dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))
    return functools.partial(entry, *args)


@intrinsic
def _prefetch(typingctx, ary, index):
    """Ask the CPU to bring the cache line of element ``index`` of C-contiguous ``ary`` (flat index) into cache.

    A hint only (LLVM's ``llvm.prefetch``: read, high locality): it changes no value,
    and an address outside the array is harmless (a prefetch never faults).  Kernels
    call it for data a later iteration will read, where the hardware prefetcher cannot
    guess the address (a stride of a kilobyte from one environment's rows to the next).
    """
    if not isinstance(ary, nbtypes.Array) or not isinstance(index, nbtypes.Integer):
        return None

    def codegen(context, builder, signature, args):
        a = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = builder.gep(a.data, [args[1]])
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [ptr.type, i32, i32, i32])
        fn = builder.module.globals.get("llvm.prefetch.p0") or ir.Function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [ptr, ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return nbtypes.void(ary, index), codegen


@intrinsic
def _fetch_add(typingctx, ary, index, value):
    """Add ``value`` to element ``index`` of the int64 C-contiguous ``ary`` atomically; return the element before.

    LLVM's ``atomicrmw add`` (sequentially consistent; ``lock xadd`` on x86): threads that
    add at once each get a distinct old value, so a counter shared by the threads of
    :mod:`polyworld._team` hands each run of work to exactly one of them.
    """
    if not (isinstance(ary, nbtypes.Array) and ary.dtype == nbtypes.int64 and isinstance(index, nbtypes.Integer)
            and isinstance(value, nbtypes.Integer)):  # fmt: skip
        return None

    def codegen(context, builder, signature, args):
        a = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = builder.gep(a.data, [args[1]])
        v = context.cast(builder, args[2], signature.args[2], nbtypes.int64)
        return builder.atomic_rmw("add", ptr, v, "seq_cst")

    return nbtypes.int64(ary, index, value), codegen


if numba.config.DISABLE_JIT:  # the kernels run as Python: the same increment, under a lock
    _FETCH_ADD_LOCK = threading.Lock()

    def _fetch_add(ary, index, value):  # noqa: F811
        with _FETCH_ADD_LOCK:
            old = int(ary[index])
            ary[index] = old + value
        return old


# ------------------------------------------------------------------------------ the cache
@functools.lru_cache(maxsize=1)
def _named_roots() -> tuple[tuple[Path, str], ...]:
    """``(directory, its place in the installed package)`` of ``polyworld`` (``""``) and of
    ``polyworld.envs`` where it lies outside it (a checkout's ``envs/``: ``"envs/"``)."""
    roots = [(Path(__file__).resolve().parent, "")]
    spec = importlib.util.find_spec("polyworld.envs")
    if spec is not None and spec.submodule_search_locations:
        for loc in spec.submodule_search_locations:
            p = Path(loc).resolve()
            if not any(r == p or r in p.parents for r, _ in roots):
                roots.append((p, spec.name.rpartition(".")[2] + "/"))
    return tuple(roots)


@functools.lru_cache(maxsize=1)
def _package_roots() -> tuple[Path, ...]:
    """The directories of ``polyworld`` and ``polyworld.envs`` (they differ in a checkout)."""
    return tuple(root for root, _ in _named_roots())


def _sources() -> list[Path]:
    files = []
    for root in _package_roots():
        files.extend(sorted(root.rglob("*.py")))
    return files


@functools.lru_cache(maxsize=1)
def source_stamp() -> str:
    """A hash of every source file of the package (its path in the installed package,
    ``envs/navigate.py``, and its contents); the freshness stamp of every cached kernel.

    The paths are those of the installed layout wherever the sources lie, so a checkout
    (``polyworld.envs`` in the repository's ``envs/``) and a wheel installed from it
    (``polyworld/envs/``) stamp the same sources alike, and either loads kernels that
    the other compiled (``tests/envs/test_wheel.py`` copies the checkout's cache).
    """
    files: dict[str, Path] = {}
    for root, place in _named_roots():
        for f in root.rglob("*.py"):
            files.setdefault(place + f.relative_to(root).as_posix(), f)
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode())
        h.update(b"\0")
        h.update(files[name].read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _user_cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "polyworld" / "numba"


def _explicit_root() -> Path | None:
    for var in ("POLYWORLD_CACHE_DIR", "NUMBA_CACHE_DIR"):
        value = os.environ.get(var)
        if value:
            return Path(value)
    return None


def _subdir(py_file: Path) -> str:
    """A directory name for a source file's folder under a shared cache root."""
    folder = py_file.parent
    return f"{folder.name}_{hashlib.sha1(str(folder).encode()).hexdigest()[:16]}"


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def _within_package(py_file: Path) -> bool:
    return any(root == py_file.parent or root in py_file.parents for root in _package_roots())


class _StampedLocator(caching._CacheLocator):
    """numba cache locator for polyworld's kernels: the package-wide source stamp."""

    def __init__(self, py_func, cache_path: Path):
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(cache_path)

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        return source_stamp()

    def get_disambiguator(self):
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        path = Path(py_file).resolve()
        if not path.exists() or not _within_package(path):
            return None  # not polyworld's: numba's own locators handle it
        portable = os.environ.get(_PORTABLE_OUT)
        explicit = _explicit_root()
        if portable:  # python -m polyworld.warmup --portable DIR: the shipped layout, under DIR
            candidates = [Path(portable) / _installed_folder(path)]
        elif explicit is not None:
            candidates = [explicit / _subdir(path)]
        else:
            candidates = [path.parent / "__pycache__", _user_cache_root() / _subdir(path)]
        for candidate in candidates:
            if _writable(candidate):
                return cls(py_func, candidate)
        return None  # nowhere writable: numba falls back to its own locators


@functools.lru_cache(maxsize=1)
def _install_locator() -> None:
    if _StampedLocator not in caching.CacheImpl._locator_classes:
        caching.CacheImpl._locator_classes.insert(0, _StampedLocator)
    nbevent.register("numba:compile", _CompileNotice())


# ------------------------------------------------------------------------------ the shipped cache
#: the CPUs the shipped kernels are compiled for (numba's NUMBA_CPU_NAME, no extra features), best first:
#: on x86-64, the x86-64-v3 level (AVX2, FMA, BMI1/2: Intel since 2013, AMD since 2015) and the baseline
PORTABLE_CPUS = {"x86_64": ("x86-64-v3", "generic")}
#: the features a CPU needs to run code compiled for each portable CPU level (LLVM's names)
_LEVEL_FEATURES = {
    "x86-64-v3": ("cx16", "popcnt", "sahf", "sse3", "sse4.1", "sse4.2", "ssse3",
                  "avx", "avx2", "bmi", "bmi2", "f16c", "fma", "lzcnt", "movbe", "xsave"),  # fmt: skip
    "generic": (),
}


def portable_cpus(arch: str | None = None) -> tuple[str, ...]:
    """The CPU levels the shipped kernels are compiled for on ``arch`` (this machine's by default)."""
    import platform

    arch = arch or platform.machine()
    return PORTABLE_CPUS.get({"AMD64": "x86_64", "amd64": "x86_64"}.get(arch, arch), ("generic",))


@functools.lru_cache(maxsize=1)
def _host_levels() -> tuple[str, ...]:
    """The shipped CPU levels this machine runs, best first."""
    from llvmlite import binding as ll

    try:
        have = {k for k, v in ll.get_host_cpu_features().items() if v}
    except RuntimeError:  # LLVM cannot tell: the baseline only
        have = set()
    return tuple(cpu for cpu in portable_cpus() if set(_LEVEL_FEATURES.get(cpu, ("?",))) <= have)


#: set by ``python -m polyworld.warmup --portable DIR`` in the process that compiles the shipped kernels
_PORTABLE_OUT = "_POLYWORLD_PORTABLE_OUT"


def shipped_dir() -> Path:
    """The folder of the kernels a wheel ships (``polyworld/_cache``; absent in a checkout)."""
    return Path(__file__).resolve().parent / "_cache"


def _installed_folder(py_file: Path) -> str:
    """The folder of a source file in the installed package: ``polyworld``, ``polyworld/geometry``,
    ``polyworld/envs`` (a checkout's ``envs/`` too): where its shipped kernels lie under :func:`shipped_dir`
    (or under the folder given to ``--portable``)."""
    for root, place in _named_roots():
        if root == py_file.parent or root in py_file.parents:
            rel = py_file.parent.relative_to(root).as_posix()
            return "/".join(p for p in ("polyworld", place.rstrip("/"), "" if rel == "." else rel) if p)
    raise ValueError(f"{py_file} is not a source file of polyworld")


def _shipped_enabled() -> bool:
    return os.environ.get("POLYWORLD_SHIPPED_CACHE", "1") != "0" and not _SHIPPED_OFF


#: set by :func:`ignore_shipped` (the native warm-up compiles what the shipped cache holds)
_SHIPPED_OFF = False


def ignore_shipped() -> None:
    """Never read the shipped kernels in this process from now on (the native warm-up compiles them)."""
    global _SHIPPED_OFF
    _SHIPPED_OFF = True


class _ShippedFallbackCache(caching.FunctionCache):
    """numba's per-function cache (under :class:`_StampedLocator`), which on a miss also reads the
    shipped kernel compiled for the best of :func:`portable_cpus` that this CPU runs (see the
    module docstring).

    numba keys an entry by ``(signature, codegen.magic_tuple(), bytecode hashes)``, the magic
    tuple being ``(target triple, CPU name, CPU features)``; the shipped entries were saved
    under ``(triple, level, "")``, so the lookup swaps the middle of the key for that.
    The shipped file is read only: whatever this process compiles is saved in the usual place.
    """

    def __init__(self, py_func):
        super().__init__(py_func)
        self._shipped = None
        if not os.environ.get(_PORTABLE_OUT):
            folder = shipped_dir() / _installed_folder(Path(inspect.getfile(py_func)).resolve())
            self._shipped = caching.IndexDataCacheFile(
                cache_path=str(folder), filename_base=self._impl.filename_base, source_stamp=source_stamp()
            )

    def _load_overload(self, sig, target_context):
        data = super()._load_overload(sig, target_context)
        if data is not None or not self._enabled or self._shipped is None or not _shipped_enabled():
            return data
        triple, _, _ = target_context.codegen().magic_tuple()
        key = self._index_key(sig, target_context.codegen())
        for level in _host_levels():
            data = self._shipped.load((key[0], (triple, level, ""), key[2]))
            if data is not None:
                return self._impl.rebuild(target_context, data)
        return None


# ------------------------------------------------------------------------------ the first-use notice
#: what a cold first use costs, for the notice (bench/coldstart.py's compile cases on a 2-core AMD EPYC)
_COLD_CPU = "about 45 s of CPU before an environment's first step, more for make_vec's"
_NOTICE = {"quiet": False, "shown": False}


def quiet_compiles(quiet: bool = True) -> None:
    """Do not print the first-use notice in this process (``python -m polyworld.warmup`` shows its own progress)."""
    _NOTICE["quiet"] = quiet


def cache_location() -> str:
    """Where this process caches polyworld's kernels, in words (see the module docstring's list)."""
    portable = os.environ.get(_PORTABLE_OUT)
    if portable:
        return portable
    explicit = _explicit_root()
    if explicit is not None:
        return str(explicit)
    if all(_writable(root / "__pycache__") for root in _package_roots()):
        return "__pycache__ beside polyworld's sources (" + ", ".join(str(r) for r in _package_roots()) + ")"
    return str(_user_cache_root())


class _CompileNotice(nbevent.Listener):
    """Prints one line on stderr when the first polyworld kernel of the process starts compiling."""

    def on_start(self, event):
        if _NOTICE["shown"] or _NOTICE["quiet"]:
            return
        dispatcher = event.data.get("dispatcher")
        func = getattr(dispatcher, "py_func", None)
        if func is None or not isinstance(getattr(dispatcher, "_cache", None), _ShippedFallbackCache):
            return
        _NOTICE["shown"] = True
        name = f"{func.__module__}.{func.__qualname__}"
        print(
            f"polyworld: compiling numba kernels ({name} and what it calls; {_COLD_CPU}). "
            f"This happens once: they are cached in {cache_location()}. "
            "`python -m polyworld.warmup` compiles them all ahead of time.",
            file=sys.stderr,
            flush=True,
        )

    def on_end(self, event):  # the line is printed at the start; nothing to add at the end
        pass


def cache_dirs() -> list[Path]:
    """Every directory that may hold polyworld's cached kernels."""
    dirs = []
    explicit = _explicit_root()
    if explicit is not None:
        dirs.extend(explicit / _subdir(f) for f in _sources())
    dirs.extend(f.parent / "__pycache__" for f in _sources())
    dirs.extend(_user_cache_root() / _subdir(f) for f in _sources())
    return sorted(set(dirs))


def clear_cache() -> int:
    """Delete every cached polyworld kernel (``*.nbi`` index and ``*.nbc`` data files)
    from every place :func:`cache_dirs` lists; returns the number of files deleted.

    Never needed for correctness (a stale kernel is never loaded); it frees disk space
    and makes the next use compile every kernel afresh.
    """
    count = 0
    for d in cache_dirs():
        if not d.is_dir():
            continue
        for f in list(d.glob("*.nbi")) + list(d.glob("*.nbc")):
            try:
                f.unlink()
                count += 1
            except FileNotFoundError:
                pass
    return count
