"""The OpenCL infrastructure (workbench.opencl) and the OpenCL variants' special cases.

Device listing and choice (WORKBENCH_OPENCL_DEVICE, bad specs), the program
cache (memory, then the binary on disk, then a corrupt binary rebuilt),
the unavailable paths (pyopencl blocked in a subprocess; no platform,
simulated), nothing opened at import or registration, and the race-free
ordered draws under heavy overdraw, on every frame-buffer dtype and layout.
Parity on random inputs is in test_opencl_parity.py; the contract checks of
test_*_contract.py run on the OpenCL variants through the registry.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from workbench import opencl as ocl
from workbench.errors import InputError, VariantUnavailableError
from workbench.registry import get_registry
from workbench.stages import line as line_stage
from workbench.stages import polyfill as poly_stage
from workbench.stages.polyfill import Polygons

REG = get_registry()
OPENCL = REG.variants(backend="opencl")
needs_opencl = pytest.mark.skipif(bool(ocl.unavailable_reason()),
                                  reason=f"OpenCL unavailable: {ocl.unavailable_reason()}")


@pytest.fixture
def device_env(monkeypatch):
    """Run with a clean device choice; restore it afterwards."""
    monkeypatch.delenv(ocl.ENV_DEVICE, raising=False)
    ocl.set_device(None)
    yield monkeypatch
    ocl.set_device(None)


def _run(code: str, env_extra: dict | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, **(env_extra or {}))
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, env=env, timeout=120)


# -- registration ------------------------------------------------------------

def test_every_opencl_variant_has_its_twins():
    ids = {v.id for v in OPENCL}
    assert {"line/bresenham@opencl", "line/dda@opencl", "line/dda_float32@opencl",
            "clip/liang_barsky@opencl", "clip/cohen_sutherland@opencl",
            "polyfill/scanline@opencl"} <= ids
    for v in OPENCL:
        assert "pyopencl" in v.requires
        assert REG.get(f"{v.stage}/{v.algorithm}@numba")
        assert REG.get(f"{v.stage}/{v.algorithm}@reference")


def test_registration_and_import_open_no_opencl():
    """Building the registry and importing workbench.opencl import no pyopencl (asking
    availability runs the platform probe, which may); loading an implementation builds
    no program (that happens on first call)."""
    out = _run("""
        import sys
        from workbench.registry import get_registry
        import workbench.opencl as ocl
        reg = get_registry()
        vs = reg.variants(backend="opencl")
        assert vs and "pyopencl" not in sys.modules
        assert all(v.available for v in vs), [v.unavailable_reason for v in vs]
        impls = [v.implementation() for v in vs]
        c = ocl.COUNTERS
        assert c.source_builds == 0 and c.binary_loads == 0 and c.memory_hits == 0, c
        print("ok")
    """)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


# -- devices -----------------------------------------------------------------

@needs_opencl
def test_list_devices_marks_one_selected(device_env):
    rows = ocl.list_devices()
    assert rows
    for r in rows:
        assert {"spec", "platform", "device", "type", "compute_units", "fp64", "selected"} <= set(r)
    assert sum(r["selected"] for r in rows) == 1
    chosen = ocl.select_device()
    assert [r for r in rows if r["selected"]][0]["spec"] == chosen.spec


@needs_opencl
def test_default_device_is_pocl_when_installed(device_env):
    names = [r["platform"] for r in ocl.list_devices()]
    if not any("Portable Computing Language" in n for n in names):
        pytest.skip("PoCL not installed")
    assert "Portable Computing Language" in ocl.select_device().platform.name


@needs_opencl
def test_select_device_by_env_var(device_env):
    first = ocl.list_devices()[0]
    device_env.setenv(ocl.ENV_DEVICE, first["platform"][:6].lower() + ":0")
    assert ocl.select_device().spec == first["spec"]
    device_env.setenv(ocl.ENV_DEVICE, first["spec"])  # platform index form
    assert ocl.select_device().spec == first["spec"]
    assert ocl.unavailable_reason() == ""


@needs_opencl
@pytest.mark.parametrize("spec, words", [
    ("no-such-platform", "no OpenCL platform matches"),
    ("portable:99", "out of range"),
    ("portable:x", "device index must be an integer"),
    ("99", "platform index 99 out of range"),
    ("portable:-1", ">= 0"),
])
def test_bad_device_spec_is_a_clear_error(device_env, spec, words):
    device_env.setenv(ocl.ENV_DEVICE, spec)
    with pytest.raises(InputError) as exc:
        ocl.select_device()
    assert exc.value.argument == ocl.ENV_DEVICE and words in str(exc.value)
    # the OpenCL variants are unavailable with that reason, and refuse to run
    assert words in ocl.unavailable_reason()
    assert words in REG.get("clip/liang_barsky@opencl").unavailable_reason
    with pytest.raises(VariantUnavailableError):
        impl = REG.get("clip/liang_barsky@opencl").implementation()  # refused, or cached and refusing to run
        impl.clip_window(np.zeros((1, 2)), np.ones((1, 2)), __import__("workbench.stages.clip").stages.clip.Window(0, 0, 1, 1))


@needs_opencl
def test_set_device_overrides_the_environment(device_env):
    device_env.setenv(ocl.ENV_DEVICE, "no-such-platform")
    ocl.set_device(ocl.list_devices()[0]["spec"])
    assert ocl.unavailable_reason() == ""
    ocl.set_device(None)
    assert "no OpenCL platform matches" in ocl.unavailable_reason()


def test_cli_opencl_device_option_and_list_devices():
    out = _run("""
        from workbench.cli import main
        raise SystemExit(main(["--opencl-device", "no-such-platform", "list", "--stage", "clip"]))
    """)
    assert out.returncode == 0, out.stderr
    if "pyopencl" not in out.stdout:  # pyopencl installed: the bad spec is the reason
        assert "clip/liang_barsky@opencl" in out.stdout and "no OpenCL platform matches" in out.stdout
    out = _run("""
        from workbench.cli import main
        raise SystemExit(main(["list", "--devices", "--json"]))
    """)
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert isinstance(rows, list)
    if not ocl.unavailable_reason():
        assert rows and sum(r["selected"] for r in rows) == 1


# -- unavailable paths ---------------------------------------------------------

def test_without_pyopencl_everything_else_works():
    """pyopencl blocked (as if not installed): the OpenCL variants are listed
    unavailable with the reason, the rest of the registry runs."""
    out = _run("""
        import sys
        sys.modules["pyopencl"] = None   # import pyopencl now fails; find_spec says missing
        import numpy as np
        from workbench.registry import get_registry
        from workbench import opencl as ocl
        from workbench.stages import line
        from workbench.cli import main
        reg = get_registry()
        vs = reg.variants(backend="opencl")
        assert vs and not any(v.available for v in vs)
        assert all("pyopencl" in v.unavailable_reason for v in vs)
        assert "pyopencl" in ocl.unavailable_reason()
        assert ocl.list_devices() == []
        others = [v for v in reg.variants(stage="line") if v.backend != "opencl"]
        assert all(v.available for v in others)
        f = line.rasterize(reg.get("line/bresenham@reference").implementation(), [[0, 0, 3, 1]])
        assert f.n == 4
        assert reg.resolve("clip", "liang_barsky").backend == "numba"
        assert main(["list", "--stage", "polyfill"]) == 0
        assert main(["list", "--devices"]) == 0
        print("ok")
    """)
    assert out.returncode == 0, out.stderr
    assert "unavailable: missing requirement pyopencl" in out.stdout
    assert "no OpenCL device" in out.stdout and out.stdout.strip().endswith("ok")


@needs_opencl
def test_without_any_platform(device_env):
    """No ICD at all (clGetPlatformIDs fails) or an empty platform list: a clear reason."""
    def no_icd():
        raise RuntimeError("clGetPlatformIDs failed: PLATFORM_NOT_FOUND_KHR")

    device_env.setattr(ocl, "_platforms", no_icd)
    ocl.set_device(None)
    assert ocl.unavailable_reason().startswith("no OpenCL platform")
    assert ocl.list_devices() == []
    with pytest.raises(VariantUnavailableError):
        ocl.require()
    device_env.setattr(ocl, "_platforms", lambda: [])
    ocl.set_device(None)
    assert ocl.unavailable_reason().startswith("no OpenCL platform")
    v = REG.get("line/bresenham@opencl")
    assert ocl.variant_unavailable_reason(v).startswith("no OpenCL platform")
    assert ocl.variant_unavailable_reason(REG.get("line/bresenham@numba")) == ""  # not an OpenCL one


# -- program cache -------------------------------------------------------------

TINY = "#pragma OPENCL FP_CONTRACT OFF\n__kernel void twice(__global long *a) { a[get_global_id(0)] *= 2; }\n"


@needs_opencl
def test_program_cache_memory_disk_and_corrupt_binary(tmp_path, monkeypatch, device_env):
    monkeypatch.setenv(ocl.ENV_CACHE, str(tmp_path / "cache"))
    src = tmp_path / "tiny.cl"
    src.write_text(TINY)
    ocl.clear_memory_caches()
    ocl.reset_counters()
    ocl.program(src)
    c = ocl.COUNTERS
    assert (c.source_builds, c.binary_loads) == (1, 0)
    bins = list((tmp_path / "cache").glob("*.bin"))
    assert len(bins) == 1 and bins[0].stat().st_size > 0
    ocl.program(src)                           # same process: memory
    assert c.memory_hits == 1 and c.source_builds == 1
    ocl.clear_memory_caches()                  # as a new process: the binary from disk
    prg = ocl.program(src)
    assert (c.source_builds, c.binary_loads, c.binary_failures) == (1, 1, 0)
    ctx, queue = ocl.context_queue()
    a = np.arange(5, dtype=np.int64)
    buf = ocl.wrap_host(ctx, a)
    prg.twice(queue, (5,), None, buf)
    ocl.sync_host(queue, buf, a)
    assert a.tolist() == [0, 2, 4, 6, 8]       # the loaded binary runs
    bins[0].write_bytes(b"not a device binary")
    ocl.clear_memory_caches()
    ocl.program(src)                           # corrupt: counted, rebuilt, rewritten
    assert (c.source_builds, c.binary_failures) == (2, 1)
    assert bins[0].read_bytes() != b"not a device binary"
    src.write_text(TINY + "// changed\n")      # another source: another key
    ocl.program(src)
    assert c.source_builds == 3 and len(list((tmp_path / "cache").glob("*.bin"))) == 2
    assert c.build_seconds > 0
    ocl.clear_memory_caches()


@needs_opencl
def test_first_call_and_build_are_timed_apart(tmp_path, monkeypatch, device_env):
    monkeypatch.setenv(ocl.ENV_CACHE, str(tmp_path / "cache"))
    ocl.clear_memory_caches()
    ocl.reset_counters()
    from workbench_plugins.line.bresenham_opencl import OpenCL

    impl = OpenCL()
    assert ocl.COUNTERS.source_builds == 0     # constructing builds nothing
    line_stage.rasterize(impl, [[0, 0, 7, 3]])
    c = ocl.COUNTERS
    assert c.source_builds == 1 and c.build_seconds > 0
    assert "line/bresenham@opencl" in c.first_calls and c.first_calls["line/bresenham@opencl"] > 0
    d = c.as_dict()
    assert d["first_calls"] == c.first_calls
    ocl.clear_memory_caches()


# -- ordered, race-free draws ----------------------------------------------------

def _reference_draw(stage, vid, batch, fb, cols):
    stage.draw(REG.get(vid).implementation(), batch, fb, cols)
    return fb


@needs_opencl
@pytest.mark.parametrize("algorithm", ["bresenham", "dda", "dda_float32"])
def test_line_draw_heavy_overdraw_keeps_order(algorithm):
    """3,000 segments through one small region, each its own colour: every pixel
    must show the last segment drawn over it (no lost or torn writes)."""
    rng = np.random.default_rng(3)
    n = 3000
    ang = rng.uniform(0, np.pi, n)
    r = rng.integers(5, 60, n)
    c = rng.integers(40, 60, (n, 2))
    segs = np.stack([c[:, 0] - r * np.cos(ang), c[:, 1] - r * np.sin(ang),
                     c[:, 0] + r * np.cos(ang), c[:, 1] + r * np.sin(ang)], axis=1).round().astype(np.int64)
    cols = rng.integers(0, 256, (n, 3)).astype(np.uint8)
    want = _reference_draw(line_stage, f"line/{algorithm}@numba", segs, np.zeros((100, 100, 3), np.uint8), cols)
    got = _reference_draw(line_stage, f"line/{algorithm}@opencl", segs, np.zeros((100, 100, 3), np.uint8), cols)
    assert np.array_equal(got, want)


@needs_opencl
@pytest.mark.parametrize("vid", ["line/bresenham@opencl", "line/dda@opencl"])
@pytest.mark.parametrize("layout", ["uint8-hw", "float32-hwc", "bool-hw", "int64-hwc2", "uint8-strided"])
def test_line_draw_every_dtype_and_layout(vid, layout):
    rng = np.random.default_rng(5)
    segs = rng.integers(-20, 60, (300, 4))
    dtype, shape = {"uint8-hw": (np.uint8, (37, 41)), "float32-hwc": (np.float32, (37, 41, 3)),
                    "bool-hw": (np.bool_, (37, 41)), "int64-hwc2": (np.int64, (37, 41, 2)),
                    "uint8-strided": (np.uint8, (37, 82, 3))}[layout]
    if dtype == np.bool_:
        cols = rng.integers(0, 2, 300).astype(bool)
    else:
        cols = rng.integers(0, 200, (300,) + shape[2:]).astype(dtype)

    def fb():
        a = np.zeros(shape, dtype)
        return a[:, ::2] if layout == "uint8-strided" else a

    ref = REG.get(vid.replace("@opencl", "@reference")).implementation()
    want = fb()
    line_stage.scatter(line_stage.rasterize(ref, segs), want, cols if cols.ndim > 1 or want.ndim == 2 else cols)
    got = fb()
    line_stage.draw(REG.get(vid).implementation(), segs, got, cols)
    assert np.array_equal(got, want)


@needs_opencl
@pytest.mark.parametrize("layout", ["uint8-hwc", "float64-hw", "bool-hw", "uint8-strided"])
def test_polyfill_draw_heavy_overdraw_keeps_order(layout):
    """600 overlapping triangles and stars: each pixel shows the last polygon covering it."""
    from workbench.workloads import random_stars, random_triangles

    tris = random_triangles(500, 64, radius=16.0, seed=2)
    stars = random_stars(100, 12, 64, radius=20.0, seed=3)
    for polys in (tris, stars):
        n = polys.n_polygons
        rng = np.random.default_rng(1)
        dtype, shape = {"uint8-hwc": (np.uint8, (64, 64, 3)), "float64-hw": (np.float64, (64, 64)),
                        "bool-hw": (np.bool_, (64, 64)), "uint8-strided": (np.uint8, (64, 128, 3))}[layout]
        cols = (rng.integers(0, 2, n).astype(bool) if dtype == np.bool_
                else rng.integers(1, 250, (n,) + shape[2:]).astype(dtype))

        def fb():
            a = np.zeros(shape, dtype)
            return a[:, ::2] if layout == "uint8-strided" else a

        want = fb()
        poly_stage.paint_spans(poly_stage.fill(REG.get("polyfill/scanline@reference").implementation(),
                                               polys, 64, 64), want, cols)
        got = fb()
        poly_stage.draw(REG.get("polyfill/scanline@opencl").implementation(), polys, got, cols)
        assert np.array_equal(got, want), layout


@needs_opencl
def test_polyfill_band_edges_and_big_polygon():
    """A polygon of many vertices (the Shell-sorted edge table) crossing every
    band boundary, on a canvas whose height is not a multiple of the band."""
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    rad = 40 + 25 * np.sin(7 * t)
    poly = Polygons.from_contours([[np.stack([70 + rad * np.cos(t), 50 + rad * np.sin(t)], 1)],
                                   [np.stack([70 + rad * np.cos(3 * t), 50 + rad * np.sin(3 * t)], 1)]],
                                  rule=["even-odd", "nonzero"])
    ref = REG.get("polyfill/scanline@reference").implementation()
    oc = REG.get("polyfill/scanline@opencl").implementation()
    for w, h in ((140, 101), (97, 37), (140, 1)):
        a, b = poly_stage.fill(ref, poly, w, h), poly_stage.fill(oc, poly, w, h)
        assert all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("prim", "j", "i0", "i1"))
        want = np.zeros((h, w, 3), np.uint8)
        poly_stage.paint_spans(a, want, np.uint8([[9, 8, 7], [1, 2, 3]]))
        got = np.zeros((h, w, 3), np.uint8)
        poly_stage.draw(oc, poly, got, np.uint8([[9, 8, 7], [1, 2, 3]]))
        assert np.array_equal(got, want)


@needs_opencl
def test_empty_batches_touch_no_opencl(device_env):
    for v in REG.variants(backend="opencl"):
        v.implementation()  # loaded while the device is valid
    device_env.setenv(ocl.ENV_DEVICE, "no-such-platform")   # any OpenCL call would now raise
    from workbench.stages.clip import clip_homogeneous, clip_window

    for v in REG.variants(stage="line", backend="opencl"):
        impl = v.implementation()
        assert line_stage.rasterize(impl, np.zeros((0, 4))).n == 0
        fb = np.zeros((4, 4, 3), np.uint8)
        line_stage.draw(impl, np.zeros((0, 4)), fb, np.zeros((0, 3), np.uint8))
        assert not fb.any()
    for v in REG.variants(stage="clip", backend="opencl"):
        assert clip_window(v.implementation(), [], [], (0, 0, 1, 1)).n == 0
        assert clip_homogeneous(v.implementation(), [], []).n == 0
    impl = REG.get("polyfill/scanline@opencl").implementation()
    empty = Polygons.from_contours([])
    assert poly_stage.fill(impl, empty, 8, 8).n == 0
