"""OpenCL plumbing shared by every ``opencl`` variant: device choice, cached contexts,
queues and built programs (in memory and as binaries on disk), and timing counters.

Nothing here touches OpenCL at import: :mod:`pyopencl` is imported inside the
functions, on first use, so building the registry opens no platform.

Device choice
-------------
A device is named by a *spec* ``"PLATFORM_SUBSTRING[:DEVICE_INDEX]"``: the
first platform whose name or vendor contains the substring (case-insensitive),
and its device of that index (default 0); a bare integer ``"1"`` or ``"1:0"``
picks platforms by index.  The spec comes from, in order: the ``spec``
argument, :func:`set_device`, the environment variable
``WORKBENCH_OPENCL_DEVICE`` (which ``workbench --opencl-device SPEC`` sets,
so worker processes inherit it), else the default: the PoCL CPU device
when PoCL is installed (``pip install workbench[opencl]`` brings pyopencl,
whose Linux wheel bundles an ICD loader and a PoCL ICD, and
pocl-binary-distribution), else the first device of the first platform.
A spec matching nothing raises :class:`~workbench.errors.InputError` naming
``WORKBENCH_OPENCL_DEVICE`` and listing the platforms.

PoCL's own knobs are environment variables read when its platform first
loads: ``POCL_MAX_PTHREAD_COUNT`` (threads of the CPU device; the benchmarks
set 2), ``POCL_CACHE_DIR`` (its kernel compiler cache).

Program cache
-------------
:func:`program` builds a ``.cl`` file once per (device, source, options) and
process, and stores the device binary under
``$WORKBENCH_OPENCL_CACHE`` (default ``$XDG_CACHE_HOME/workbench/opencl``,
``~/.cache/workbench/opencl``) as ``<sha256 of source, options, platform,
device, driver>.bin``.  A later process loads the binary (a stale or corrupt
one is rebuilt from source and overwritten).  :data:`COUNTERS` records
source builds, binary loads, binary failures, memory hits and the seconds
spent building, so tests and benchmarks can tell a build from a cache hit.

Availability
------------
The registry decides availability from ``Variant.requires`` with
``find_spec`` only, so an installed pyopencl without any platform would be
listed as available.  :func:`unavailable_reason` is the richer check (no
pyopencl / pyopencl broken / no platform / no device / a bad device spec),
:func:`variant_unavailable_reason` applies it to an ``opencl`` variant
(meant to be called by ``Variant.unavailable_reason`` once the registry
supports such a hook), and
the variants call :func:`require` before any OpenCL work, raising
:class:`~workbench.errors.VariantUnavailableError` with the reason.

Conventions of the OpenCL backends (the variants in ``workbench_plugins``)
-------------------------------------------------------------------------
* Same algorithm as the Numba twin, same integer outputs, bit for bit;
  float outputs (clipping) are bit-identical too (stated tolerance 0 ulp).
  Every kernel source has ``#pragma OPENCL FP_CONTRACT OFF`` (no fused
  multiply-add) and no ``-cl-mad-enable`` / fast-math options, so float
  operations round exactly as NumPy's.  NaN outputs are written as NumPy's
  NaN bits (0x7ff8000000000000): OpenCL's ``NAN`` macro is the float NaN
  widened, whose payload bits differ (found by the bit-for-bit tests).
* Buffers wrap the NumPy arrays (``USE_HOST_PTR``, :func:`wrap_host`): on
  a CPU device the kernels read and write NumPy memory with no copy (for
  1M clip segments a copy in and out costs about as much as the clipping).
* Ordered draws ("later primitives overwrite earlier ones") are race-free
  by **bands**: a work item owns a horizontal band of rows, loops over the
  primitives in order and writes only inside its band (plain stores).  The
  alternative, an owner buffer with ``atomic_max`` of the primitive index
  per pixel and a resolve pass, gives the same picture but measured 4x
  slower on PoCL (lock-prefixed compare-and-swap per pixel).  Band kernels
  run with work-groups of size 1 so the bands spread over the compute units.
* PoCL's ``floor()`` on double is a library call: replacing
  ``(long)floor(v)`` by truncation corrected for negative values made the
  DDA kernels 2.5x faster, with identical results.

Region fill stays on the CPU backends
-------------------------------------
A flood fill's answer (the seed's connected component) is unique, so a
parallel formulation gives identical masks; the question is its cost.
Iterative label propagation (every pixel of the seed's value joins when a
neighbour has joined, tile by tile) needs as many rounds as the region's
geodesic diameter in tiles, which a spiral or maze region makes O(H W /
tile side): unbounded by the image size in any useful sense, against the
span fill's O(H W) single pass.  A sound bounded formulation exists:
parallel connected-component labelling with union-find on atomic_min
(e.g. Playne & Hawick, IEEE TPDS 2018), then mask = label == label[seed];
it labels every component, not just the seed's, so on a CPU device it does
more work than the span fill it would replace.  It is left for a GPU round.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError, VariantUnavailableError

ENV_DEVICE = "WORKBENCH_OPENCL_DEVICE"
ENV_CACHE = "WORKBENCH_OPENCL_CACHE"

_LOCK = threading.RLock()
_OVERRIDE: str | None = None              # set_device(): the CLI's --opencl-device
_CONTEXTS: dict[str, tuple[Any, Any]] = {}  # device key -> (context, queue)
_PROGRAMS: dict[tuple, Any] = {}
_REASON: tuple[str, str] | None = None    # cached (device spec, unavailable_reason())


@dataclass
class Counters:
    """What the program cache did in this process (see :func:`program`)."""

    source_builds: int = 0     # programs compiled from source
    binary_loads: int = 0      # programs loaded from a cached binary
    binary_failures: int = 0   # cached binaries that failed to load (rebuilt from source)
    memory_hits: int = 0       # programs found already built in this process
    build_seconds: float = 0.0  # time spent in clBuildProgram, from source or binary
    last_build_seconds: float = 0.0
    first_calls: dict[str, float] = field(default_factory=dict)  # variant -> seconds of its first call

    def as_dict(self) -> dict:
        return dict(self.__dict__, first_calls=dict(self.first_calls))


COUNTERS = Counters()


def reset_counters() -> None:
    """Zero :data:`COUNTERS` (the caches themselves are kept)."""
    COUNTERS.__init__()


# -- availability ------------------------------------------------------------

def unavailable_reason() -> str:
    """Empty when an OpenCL device can be used, else why not: pyopencl missing,
    no platform (no ICD installed), no device, or a bad ``WORKBENCH_OPENCL_DEVICE``.

    The first call imports pyopencl and enumerates the platforms (once per
    process; :func:`set_device` clears the cached answer)."""
    global _REASON
    with _LOCK:
        spec = current_spec()
        if _REASON is None or _REASON[0] != spec:
            _REASON = (spec, _find_reason())
        return _REASON[1]


def variant_unavailable_reason(variant) -> str:
    """The extra availability check of a Variant of backend ``opencl``, to run
    after the registry's ``requires`` check passed: :func:`unavailable_reason`
    (empty for other backends).  Never consults ``variant.unavailable_reason``,
    so the registry can call it from there (``Variant.check``, proposed)."""
    if variant.backend != "opencl":
        return ""
    return unavailable_reason()


def _has_pyopencl() -> bool:
    """pyopencl importable, found without importing (a module blocked in
    ``sys.modules`` counts as missing)."""
    try:
        return importlib.util.find_spec("pyopencl") is not None
    except (ImportError, ValueError):
        return False


def _find_reason() -> str:
    if not _has_pyopencl():
        return "missing requirement pyopencl (pip install 'workbench[opencl]')"
    try:
        importlib.import_module("pyopencl")
    except Exception as exc:  # a broken install (no libOpenCL) must not crash listing
        return f"pyopencl cannot be imported: {exc}"
    try:
        platforms = _platforms()
    except Exception as exc:  # clGetPlatformIDs fails with no ICD at all
        return f"no OpenCL platform ({_short(exc)})"
    if not platforms:
        return "no OpenCL platform (install an ICD, e.g. pip install pocl-binary-distribution)"
    if not any(devs for _, devs in platforms):
        return "no OpenCL device on any platform"
    try:
        select_device()
    except InputError as exc:
        return str(exc)
    return ""


def require() -> None:
    """Raise :class:`VariantUnavailableError` when OpenCL cannot be used."""
    reason = unavailable_reason()
    if reason:
        raise VariantUnavailableError(f"OpenCL is unavailable: {reason}")


def _short(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__


_PLATFORMS: list | None = None


def _platforms():
    """``[(platform, [devices])]``, enumerated once per process (until
    :func:`clear_memory_caches`); a platform whose devices cannot be listed has none."""
    global _PLATFORMS
    if _PLATFORMS is not None:
        return _PLATFORMS
    import pyopencl as cl

    out = []
    for p in cl.get_platforms():
        try:
            devs = p.get_devices()
        except Exception:  # clGetDeviceIDs: CL_DEVICE_NOT_FOUND
            devs = []
        out.append((p, devs))
    _PLATFORMS = out
    return out


# -- device choice -----------------------------------------------------------

@dataclass(frozen=True)
class DeviceChoice:
    """A chosen device: the pyopencl objects and a stable text key."""

    platform: Any
    device: Any
    platform_index: int
    device_index: int

    @property
    def key(self) -> str:
        return f"{self.platform.name}|{self.device.name}|{self.device_index}"

    @property
    def spec(self) -> str:
        return f"{self.platform_index}:{self.device_index}"

    def describe(self) -> str:
        return f"{self.device.name.strip()} on {self.platform.name.strip()} ({self.spec})"


def current_spec() -> str:
    """The device spec in force: set_device(), else the environment, else '' (default)."""
    if _OVERRIDE is not None:
        return _OVERRIDE
    return os.environ.get(ENV_DEVICE, "").strip()


def set_device(spec: str | None) -> None:
    """Choose the device for the rest of the process, over the environment;
    ``None`` returns to the environment / default.  Validated on first use."""
    global _OVERRIDE, _REASON
    with _LOCK:
        _OVERRIDE = spec.strip() if spec is not None else None
        _REASON = None


def _parse_spec(spec: str) -> tuple[str, int]:
    if ":" in spec:
        text, _, idx = spec.rpartition(":")
    else:
        text, idx = spec, "0"
    try:
        index = int(idx)
    except ValueError:
        raise InputError(ENV_DEVICE, f"device index must be an integer in {spec!r} "
                                     "(format PLATFORM_SUBSTRING[:DEVICE_INDEX])") from None
    if index < 0:
        raise InputError(ENV_DEVICE, f"device index must be >= 0 in {spec!r}")
    return text.strip(), index


def select_device(spec: str | None = None) -> DeviceChoice:
    """The device named by ``spec`` (see the module docstring), or the one in force.

    Raises :class:`InputError` (argument ``WORKBENCH_OPENCL_DEVICE``) when the
    spec names no platform or an out-of-range device, and
    :class:`VariantUnavailableError` when pyopencl or every platform is missing.
    """
    if not _has_pyopencl():
        raise VariantUnavailableError("OpenCL is unavailable: missing requirement pyopencl")
    spec = current_spec() if spec is None else spec.strip()
    try:
        platforms = _platforms()
    except Exception as exc:
        raise VariantUnavailableError(f"OpenCL is unavailable: no platform ({_short(exc)})") from None
    names = ", ".join(f"{k}: {p.name.strip()}" for k, (p, _) in enumerate(platforms)) or "none"
    if not spec:
        order = sorted(range(len(platforms)),
                       key=lambda k: (not _is_pocl(platforms[k][0]), not platforms[k][1], k))
        for k in order:
            if platforms[k][1]:
                return DeviceChoice(platforms[k][0], platforms[k][1][0], k, 0)
        raise VariantUnavailableError("OpenCL is unavailable: no device on any platform")
    text, index = _parse_spec(spec)
    if text.isdigit():
        k = int(text)
        if k >= len(platforms):
            raise InputError(ENV_DEVICE, f"platform index {k} out of range in {spec!r}; platforms: {names}")
        matches = [k]
    else:
        matches = [k for k, (p, _) in enumerate(platforms)
                   if text.lower() in p.name.lower() or text.lower() in p.vendor.lower()]
        if not matches:
            raise InputError(ENV_DEVICE, f"no OpenCL platform matches {text!r}; platforms: {names}")
    k = matches[0]
    plat, devs = platforms[k]
    if index >= len(devs):
        raise InputError(ENV_DEVICE, f"platform {plat.name.strip()!r} has {len(devs)} device(s), "
                                     f"index {index} out of range in {spec!r}")
    return DeviceChoice(plat, devs[index], k, index)


def _is_pocl(platform) -> bool:
    return "portable computing language" in platform.name.lower() or "pocl" in platform.vendor.lower()


def list_devices() -> list[dict]:
    """Every platform's devices as dicts (``spec``, ``platform``, ``device``,
    ``type``, ``compute_units``, ``global_mem_mb``, ``fp64``, ``version``,
    ``selected``).  Empty without pyopencl or without platforms."""
    if not _has_pyopencl():
        return []
    try:
        import pyopencl as cl

        platforms = _platforms()
    except Exception:
        return []
    try:
        chosen = select_device().key
    except Exception:
        chosen = None
    rows = []
    for k, (p, devs) in enumerate(platforms):
        for d, dev in enumerate(devs):
            choice = DeviceChoice(p, dev, k, d)
            rows.append({
                "spec": choice.spec, "platform": p.name.strip(), "vendor": p.vendor.strip(),
                "device": dev.name.strip(), "type": cl.device_type.to_string(dev.type),
                "compute_units": int(dev.max_compute_units),
                "global_mem_mb": int(dev.global_mem_size) // (1 << 20),
                "fp64": "cl_khr_fp64" in dev.extensions, "version": dev.version.strip(),
                "driver": dev.driver_version.strip(), "selected": choice.key == chosen,
            })
    return rows


# -- contexts, queues, programs ----------------------------------------------

def context_queue(choice: DeviceChoice | None = None):
    """``(context, queue)`` of the chosen device, created once per process."""
    import pyopencl as cl

    choice = choice or select_device()
    with _LOCK:
        if choice.key not in _CONTEXTS:
            ctx = cl.Context([choice.device])
            _CONTEXTS[choice.key] = (ctx, cl.CommandQueue(ctx, choice.device))
        return _CONTEXTS[choice.key]


def cache_dir() -> Path:
    """Where program binaries are stored (see the module docstring)."""
    if os.environ.get(ENV_CACHE):
        return Path(os.environ[ENV_CACHE])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "workbench" / "opencl"


def _cache_key(source: str, options: tuple[str, ...], choice: DeviceChoice) -> str:
    import pyopencl as cl

    h = hashlib.sha256()
    for part in (source, "\0".join(options), choice.platform.name, choice.platform.version,
                 choice.device.name, choice.device.driver_version, cl.VERSION_TEXT):
        h.update(part.encode())
        h.update(b"\1")
    return h.hexdigest()


def program(path: str | os.PathLike, options: tuple[str, ...] | list[str] = (),
            choice: DeviceChoice | None = None, includes: tuple = ()):
    """The built program of the ``.cl`` file ``path`` for the chosen device.

    ``includes`` are ``.cl`` files whose text is prepended, in order (shared
    helpers of several kernels; part of the cache key like the source).

    Built once per process (memory cache); across processes the device
    binary is loaded from the disk cache when present and valid, else the
    source is compiled and its binary stored.  Build failures of the source
    raise (they are bugs); a failing cached binary is counted and rebuilt.
    """
    import pyopencl as cl

    choice = choice or select_device()
    ctx, _ = context_queue(choice)
    source = "".join(Path(f).read_text() + "\n" for f in includes) + Path(path).read_text()
    options = tuple(options)
    key = (choice.key, str(path), source, options)
    with _LOCK:
        if key in _PROGRAMS:
            COUNTERS.memory_hits += 1
            return _PROGRAMS[key]
        digest = _cache_key(source, options, choice)
        file = cache_dir() / f"{digest}.bin"
        prg = None
        t = time.perf_counter()
        if file.is_file():
            try:
                prg = cl.Program(ctx, [choice.device], [file.read_bytes()]).build(options=list(options))
                COUNTERS.binary_loads += 1
            except Exception:
                prg = None
                COUNTERS.binary_failures += 1
        if prg is None:
            prg = cl.Program(ctx, source).build(options=list(options))
            COUNTERS.source_builds += 1
            _store(file, prg)
        dt = time.perf_counter() - t
        COUNTERS.build_seconds += dt
        COUNTERS.last_build_seconds = dt
        _PROGRAMS[key] = prg
        return prg


def _store(file: Path, prg) -> None:
    """Write the program's binary atomically; a read-only cache is not an error."""
    try:
        binaries = prg.get_info(__import__("pyopencl").program_info.BINARIES)
        if not binaries or not binaries[0]:
            return
        file.parent.mkdir(parents=True, exist_ok=True)
        tmp = file.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(bytes(binaries[0]))
        os.replace(tmp, file)
    except OSError:
        pass


def clear_memory_caches() -> None:
    """Forget contexts, queues and built programs of this process (tests use this
    to exercise the disk cache); the next :func:`program` call loads or builds again."""
    global _PLATFORMS, _REASON
    with _LOCK:
        _PROGRAMS.clear()
        _CONTEXTS.clear()
        _PLATFORMS = None
        _REASON = None


class Kernels:
    """Lazy access to one ``.cl`` file's kernels for the device in force.

    The program is built (or loaded from the binary cache) on the first
    attribute access, never at construction, and rebuilt for a new device
    when :func:`set_device` changes the choice.  ``first_call(name)`` times
    a variant's first call into :data:`COUNTERS.first_calls`.
    """

    def __init__(self, path: str | os.PathLike, options: tuple[str, ...] = (), includes: tuple = ()):
        self.path = Path(path)
        self.options = tuple(options)
        self.includes = tuple(Path(f) for f in includes)
        self._key = None
        self._prg = None
        self._kernels: dict[str, Any] = {}

    def _current(self):
        require()
        choice = select_device()
        if self._key != choice.key:
            self._prg = program(self.path, self.options, choice, self.includes)
            self._kernels = {}
            self._key = choice.key
            self._ctx_queue = context_queue(choice)
            self._device = choice.device
        return self._prg

    @property
    def context(self):
        """The context of the device in force (building the program if needed)."""
        self._current()
        return self._ctx_queue[0]

    @property
    def queue(self):
        self._current()
        return self._ctx_queue[1]

    @property
    def device(self):
        self._current()
        return self._device

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        prg = self._current()
        k = self._kernels.get(name)
        if k is None:
            import pyopencl as cl

            k = self._kernels[name] = cl.Kernel(prg, name)
        return k


# -- buffers -----------------------------------------------------------------

def to_device(ctx, array):
    """A read-only buffer holding a copy of ``array`` (at least 1 byte, so
    empty arrays are valid kernel arguments)."""
    import numpy as np
    import pyopencl as cl

    mf = cl.mem_flags
    a = np.ascontiguousarray(array)
    if a.nbytes == 0:
        a = np.zeros(1, dtype=a.dtype)
    return cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a)


def empty_buffer(ctx, nbytes: int, flags=None):
    """An uninitialised device buffer of ``max(nbytes, 1)`` bytes."""
    import pyopencl as cl

    return cl.Buffer(ctx, flags if flags is not None else cl.mem_flags.READ_WRITE, size=max(int(nbytes), 1))


def from_device(queue, buffer, array) -> None:
    """Copy ``buffer`` into the host ``array`` (blocking); nothing for empty arrays."""
    import pyopencl as cl

    if array.nbytes:
        cl.enqueue_copy(queue, array, buffer, is_blocking=True)



def wrap_host(ctx, array, writable: bool = True):
    """A buffer over the host ``array`` itself (``USE_HOST_PTR``): on a CPU
    device such as PoCL the kernel reads and writes the NumPy memory with no
    copy.  Finish with :func:`sync_host` before reading a written array."""
    import pyopencl as cl

    mf = cl.mem_flags
    if array.nbytes == 0:
        return empty_buffer(ctx, 1)
    flags = (mf.READ_WRITE if writable else mf.READ_ONLY) | mf.USE_HOST_PTR
    return cl.Buffer(ctx, flags, hostbuf=array)


def sync_host(queue, buffer, array) -> None:
    """Make the device's writes to a :func:`wrap_host` buffer visible in ``array``
    (map for reading, then unmap: no copy where the device uses the host memory)."""
    import pyopencl as cl

    if array.nbytes == 0:
        return
    mapped, _ = cl.enqueue_map_buffer(queue, buffer, cl.map_flags.READ, 0, (array.nbytes,), "uint8",
                                      is_blocking=True)
    mapped.base.release()


def run(kernel, queue, n: int, *args, local: int | None = None) -> None:
    """Run ``kernel`` over ``n`` work items and wait for it (nothing for n == 0).

    Waiting here keeps every argument (buffers made inline included) alive
    until the kernel is done: releasing a ``USE_HOST_PTR`` buffer while a
    kernel still uses it crashed PoCL intermittently (a segfault in about one
    benchmark run in three, before this wait).

    ``local``: the work-group size; ``None`` lets the implementation choose.
    Kernels with few, long work items (one per band of rows) pass 1, so each
    work item is a work-group of its own and the device spreads them over
    its compute units (PoCL would otherwise make one group of all 16-32 and
    run it on one thread)."""
    if n > 0:
        kernel(queue, (int(n),), None if local is None else (int(local),), *args)
        queue.finish()
