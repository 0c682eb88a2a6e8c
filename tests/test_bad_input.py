"""Regression tests from an adversarial review of the stage boundaries: every
bad input gets an InputError naming the argument, prebuilt batches are
re-validated, values never wrap, and every exact variant agrees at the limits."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.cli import main
from workbench.errors import InputError
from workbench.registry import get_registry
from workbench.stages import clip, line, line_aa, polyfill, region_fill, triangulate
from workbench.stages.line import Segments
from workbench.stages.polyfill import Polygons

REG = get_registry()


def impl(vid):
    return REG.get(vid).implementation()


def ids(stage):
    return [v.id for v in REG.variants(stage=stage, available=True)]


@pytest.mark.parametrize("vid", ids("polyfill"))
def test_translated_polygon_out_of_range_is_refused(vid):
    p = Polygons.from_contours([[[[-2 ** 22, 0], [2 ** 22, 0], [2 ** 22, 2 ** 22]]]])
    with pytest.raises(InputError, match="fixed-point range"):
        polyfill.fill(impl(vid), p.translated(-2 ** 30, 0), 16, 16)


@pytest.mark.parametrize("vid", ids("polyfill"))
def test_hand_built_polygons_are_revalidated(vid):
    v = np.array([[0.0, 0], [4, 0], [0, 4]])
    bad = Polygons(v, np.array([0, 7]), np.array([0, 1]), np.zeros(1, np.uint8))
    with pytest.raises(InputError, match="contour_start"):
        polyfill.fill(impl(vid), bad, 8, 8)
    huge = Polygons(v * 1e9, np.array([0, 3]), np.array([0, 1]), np.zeros(1, np.uint8))
    with pytest.raises(InputError, match="fixed-point range"):
        polyfill.fill(impl(vid), huge, 8, 8)


@pytest.mark.parametrize("vid", ids("line"))
def test_int64_min_endpoint_is_refused(vid):
    for bad in ([[-2 ** 63, 0, 0, 0]], [[0, 0, 3, -2 ** 63]]):
        with pytest.raises(InputError, match="16777216"):
            line.rasterize(impl(vid), np.array(bad, dtype=np.int64))
        with pytest.raises(InputError):
            line.draw(impl(vid), np.array(bad, dtype=np.int64), np.zeros((4, 4), np.uint8), 9)


def test_hand_built_segments_are_revalidated():
    with pytest.raises(InputError, match="segments"):
        line.rasterize(impl("line/bresenham@reference"), Segments([0], [0], [3], [1]))
    ok = Segments(*(np.array([v], dtype=np.int32) for v in (0, 0, 3, 1)))
    assert line.rasterize(impl("line/bresenham@reference"), ok).n == 4


@pytest.mark.parametrize("vid", ids("triangulate"))
def test_square_at_the_coordinate_limit(vid):
    m = 2 ** 22
    for contour in ([[-m, -m], [m, -m], [m, m], [-m, m]], [[-m, m], [m, m], [m, -m], [-m, -m]]):
        t = triangulate.triangulate(impl(vid), Polygons.from_contours([[contour]]))
        ref = triangulate.triangulate(impl("triangulate/ear_clipping@reference"), Polygons.from_contours([[contour]]))
        assert t.tri.tolist() == ref.tri.tolist() and t.n == 2


@pytest.mark.parametrize("dtype", [">u2", np.float16, np.longdouble, ">f8"])
@pytest.mark.parametrize("vid", ids("line") + ids("polyfill"))
def test_unsupported_framebuffer_dtypes_are_refused(vid, dtype):
    fb = np.zeros((4, 4, 3), dtype)
    with pytest.raises(InputError, match="framebuffer"):
        if vid.startswith("line"):
            line.draw(impl(vid), [[0, 0, 3, 0]], fb, [1, 2, 3])
        else:
            polyfill.draw(impl(vid), Polygons.from_triangles([[[0, 0], [3, 0], [0, 3]]]), fb, [1, 2, 3])


@pytest.mark.parametrize("vid", ids("region_fill"))
def test_longdouble_image_is_refused(vid):
    with pytest.raises(InputError, match="image"):
        region_fill.region(impl(vid), np.zeros((4, 4), np.longdouble), (0, 0))


@pytest.mark.parametrize("bad", [[[0, 0, 1], [1, 2, 3, 4]], [[0, 0, 1, 1], "abcd"]])
def test_ragged_segments(bad):
    with pytest.raises(InputError) as exc:
        line.rasterize(impl("line/bresenham@reference"), bad)
    assert exc.value.argument == "segments"


@pytest.mark.parametrize("bad", [[[(1, 1), (8, 2), (3,)]], "tri"])
def test_ragged_triangles(bad):
    with pytest.raises(InputError, match="triangles"):
        Polygons.from_triangles(bad)


@pytest.mark.parametrize("colour", [[1, 2], [300, 0, 0], [-1, 0, 0], [0.5, 0, 0], [np.nan, 0, 0], "red", None])
def test_colours_never_wrap(colour):
    fb = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(InputError, match="colours"):
        line.draw(impl("line/bresenham@numba"), [[0, 0, 3, 0]], fb, colour)
    assert not fb.any()


@pytest.mark.parametrize("args", [([[5]],), (5,), (None,), ([[[[0, 0], [1, 1], [0, 1]]]], "winding")])
def test_polygon_constructor_errors(args):
    with pytest.raises(InputError):
        Polygons.from_contours(*args)


@pytest.mark.parametrize("cs, ps", [(None, [0, 1]), (["0", "x"], [0, 1]), ([0, 1.5, 3], [0, 2]), ([0, 3], [0, 1.9])])
def test_polygon_offsets_must_be_integers(cs, ps):
    with pytest.raises(InputError):
        Polygons.from_arrays(np.zeros((3, 2)), cs, ps)


@pytest.mark.parametrize("value", [None, {"a": 1}, "x", 300, -1, 2.5, np.nan, 1e30])
def test_fill_values_never_wrap(value):
    img = np.zeros((4, 4), np.uint8)
    with pytest.raises(InputError, match="value"):
        region_fill.flood_fill(impl("region_fill/span@numba"), img, (0, 0), value)
    assert not img.any()


def test_float_images_take_nan_and_inf_fill_values():
    img = np.zeros((3, 3), np.float32)
    region_fill.flood_fill(impl("region_fill/span@numba"), img, (0, 0), np.inf)
    assert np.isinf(img).all()


@pytest.mark.parametrize("vid", ids("clip"))
def test_empty_clip_batches(vid):
    r = clip.clip_window(impl(vid), [], [], (0, 0, 1, 1))
    assert r.n == 0 and r.p0.shape == (0, 2)
    r = clip.clip_homogeneous(impl(vid), np.zeros((0,)), np.zeros((0,)))
    assert r.n == 0 and r.p0.shape == (0, 4)


def test_line_aa_boundary_counts_two_pixels_per_step():
    m = line.MAX_COORD
    segs = np.array([[-m, 0, m, 1]] * 5)   # 5 x (2^25 + 1) one-per-step fragments fit, twice that does not
    with pytest.raises(InputError, match="fragments"):
        line_aa.rasterize(impl("line_aa/wu@reference"), segs)


@pytest.mark.parametrize("content, message", [
    (b"\x00\x01\xff", "not UTF-8"),
    (b"[canvas]\nwidth = 4\nheight = 4\n[[items]]\ntype = 'polygon'\ncontours = " + b"[" * 3000 + b"]" * 3000, "nested too deeply"),
    (b"[canvas]\nwidth = 4\nheight = 4\n[[items]]\ntype = 'fill'\nseed = [0, 0]\nconnectivity = 8.0\n", "connectivity"),
])
def test_cli_scene_errors_without_traceback(capsys, tmp_path, content, message):
    scene = tmp_path / "s.toml"
    scene.write_bytes(content)
    assert main(["draw", str(scene), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_output_is_a_folder(capsys, tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[canvas]\nwidth = 4\nheight = 4\n")
    assert main(["draw", str(scene), "-o", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.tmp"))
