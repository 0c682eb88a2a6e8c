"""Built-in meshes, primitive conversions and OBJ files (workbench.scene3d.meshes / obj)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.scene3d import meshes as mk
from workbench.scene3d.obj import load_obj, parse_obj


def edge_counts(tris):
    """Undirected edge -> number of triangles using it; and whether each directed edge is used once."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    und, counts = np.unique(np.sort(e, axis=1), axis=0, return_counts=True)
    directed_unique = len(np.unique(e, axis=0)) == len(e)
    return und, counts, directed_unique


def assert_closed(mesh):
    und, counts, directed = edge_counts(mesh.triangles)
    assert np.all(counts == 2), "every edge must be shared by exactly two triangles"
    assert directed, "orientation must be consistent (each directed edge once)"
    V = len(np.unique(mesh.triangles))
    assert V - len(und) + len(mesh.triangles) == 2, "Euler characteristic"


def assert_outward(mesh, centre=(0, 0, 0)):
    p = mesh.positions
    t = mesh.triangles
    n = mk.face_normals(p, t)
    c = p[t].mean(axis=1) - np.asarray(centre)
    assert np.all(np.einsum("ij,ij->i", n, c) > 0), "faces must be counter-clockwise seen from outside"


@pytest.mark.parametrize("base, faces", list(mk.SPHERE_BASES.items()))
@pytest.mark.parametrize("depth", [0, 1, 3])
def test_sphere(base, faces, depth):
    m = mk.sphere(depth, base, radius=2.5)
    assert m.triangles.shape == (faces * 4 ** depth, 3) and m.triangles.dtype == np.int64
    assert np.allclose(np.linalg.norm(m.positions, axis=1), 2.5)
    assert np.allclose(m.normals, m.positions / 2.5)
    assert np.all(np.einsum("ij,ij->i", m.normals, m.positions) > 0)
    assert len(m.positions) == 2 + len(m.triangles) // 2        # no duplicate vertices
    assert len(np.unique(np.round(m.positions, 9), axis=0)) == len(m.positions)
    assert_closed(m)
    assert_outward(m)
    assert m.convex and m.exact_normal == ("sphere", (0.0, 0.0, 0.0), 2.5)


def test_icosphere_of_the_benchmark():
    t0 = time.perf_counter()
    m = mk.icosphere(6)
    elapsed = time.perf_counter() - t0
    assert m.triangles.shape == (81_920, 3) and m.positions.shape == (40_962, 3)
    assert elapsed < 1.0, f"icosphere(6) took {elapsed:.2f} s"
    assert_closed(m)


def test_terrain_million_triangles_fast():
    mk.terrain(8)                                  # warm up
    t0 = time.perf_counter()
    m = mk.terrain(707, seed=3)
    elapsed = time.perf_counter() - t0
    assert m.triangles.shape == (2 * 707 ** 2, 3) and m.positions.shape == (708 ** 2, 3)
    assert elapsed < 1.0, f"terrain(707) took {elapsed:.2f} s"


def test_terrain_properties():
    m = mk.terrain(32, seed=5, size=4.0, height=0.7, octaves=4)
    assert np.array_equal(m.positions, mk.terrain(32, seed=5, size=4.0, height=0.7, octaves=4).positions)
    assert not np.array_equal(m.positions, mk.terrain(32, seed=6, size=4.0, height=0.7, octaves=4).positions)
    assert np.abs(m.positions[:, 1]).max() <= 0.7 and np.ptp(m.positions[:, 1]) > 0.05
    assert np.allclose(m.positions[:, [0, 2]].min(0), -2) and np.allclose(m.positions[:, [0, 2]].max(0), 2)
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1) and np.all(m.normals[:, 1] > 0)
    fn = mk.face_normals(m.positions, m.triangles)
    assert np.all(fn[:, 1] > 0), "triangles face +y"
    # the height-field normals agree with the mesh's own normals
    assert np.mean(np.einsum("ij,ij->i", m.normals, mk.vertex_normals(m.positions, m.triangles))) > 0.99
    assert m.colours.shape == m.positions.shape and m.colours.min() >= 0 and m.colours.max() <= 1


def test_plane():
    m = mk.plane(4.0, 3)
    assert m.triangles.shape == (18, 3) and m.positions.shape == (16, 3)
    assert np.all(m.positions[:, 1] == 0) and np.allclose(m.normals, [0, 1, 0])
    fn = mk.face_normals(m.positions, m.triangles, unit=True)
    assert np.allclose(fn, [0, 1, 0])
    assert np.isclose(np.linalg.norm(fn * 0 + mk.face_normals(m.positions, m.triangles), axis=1).sum() / 2, 16)


@pytest.mark.parametrize("faceted", [False, True])
def test_colour_cube(faceted):
    m = mk.colour_cube(faceted=faceted)
    assert m.triangles.shape == (12, 3)
    assert np.abs(m.positions).max() == 1 and m.convex
    assert_outward(m)
    if not faceted:
        assert_closed(m)
        assert np.allclose(m.normals, m.positions / np.sqrt(3))
    else:
        fn = mk.face_normals(m.positions, m.triangles, unit=True)
        assert np.allclose(m.normals[m.triangles[:, 0]], fn)
    colours = {tuple(p): tuple(c) for p, c in zip(m.positions.tolist(), m.colours.tolist())}
    assert colours[(-1, -1, 1)] == (0, 0, 0) and colours[(1, 1, -1)] == (1, 1, 1)   # black, white
    assert colours[(-1, 1, 1)] == (1, 0, 0) and colours[(-1, -1, -1)] == (0, 0, 1)  # red, blue
    assert len(set(colours.values())) == 8


@pytest.mark.parametrize("depth", [0, 1, 3])
def test_gasket(depth):
    m = mk.gasket3d(depth)
    assert m.triangles.shape == (4 ** (depth + 1), 3)
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1)
    # each tetrahedron's faces point away from its own centre
    tet_centres = np.repeat(m.positions.reshape(-1, 12, 3).mean(axis=1), 4, axis=0)
    n = mk.face_normals(m.positions, m.triangles)
    assert np.all(np.einsum("ij,ij->i", n, m.positions[m.triangles].mean(1) - tet_centres) > 0)
    assert np.linalg.norm(m.positions, axis=1).max() <= 1 + 1e-12
    # the tetrahedra are half-size copies: volume shrinks by (1/2)^3 per level, 4 copies each
    edge = np.linalg.norm(m.positions[1] - m.positions[0])
    assert np.isclose(edge, np.sqrt(8 / 3) / 2 ** depth)


def test_vertex_normals_area_weighted_and_degenerate():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [5, 5, 5], [1, 1, 0]], float)
    tris = np.array([[0, 1, 2], [0, 3, 1], [4, 4, 5]])
    n = mk.vertex_normals(pos, tris)
    assert np.allclose(n[0], np.array([0, 1, 1]) / np.sqrt(2))     # two faces of equal area
    assert np.allclose(n[2], [0, 0, 1]) and np.allclose(n[3], [0, 1, 0])
    big = mk.vertex_normals(np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0, 1], [1, 0, 0]], float),
                            np.array([[0, 1, 2], [0, 3, 4]]))
    assert big[0][2] > 10 * big[0][1] > 0                           # weighted by area
    assert np.array_equal(n[4], [0, 0, 0]) and np.array_equal(n[5], [0, 0, 0])   # degenerate only: zero


@given(st.lists(st.integers(0, 20), max_size=30))
def test_strip_and_fan_conversions(idx):
    tris = mk.strip_to_triangles(idx)
    expect = []
    for k in range(len(idx) - 2):
        t = (idx[k], idx[k + 1], idx[k + 2]) if k % 2 == 0 else (idx[k + 1], idx[k], idx[k + 2])
        if len(set(t)) == 3:
            expect.append(t)
    assert [tuple(t) for t in tris.tolist()] == expect
    fan = mk.fan_to_triangles(idx)
    expect = [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)
              if len({idx[0], idx[k], idx[k + 1]}) == 3]
    assert [tuple(t) for t in fan.tolist()] == expect
    assert mk.strip_to_lines(idx).shape == (max(len(idx) - 1, 0), 2)
    assert mk.loop_to_lines(idx).shape == ((len(idx) if len(idx) >= 2 else 0), 2)


def test_strip_keeps_orientation():
    """A strip over a planar grid: every triangle faces the same way."""
    pos = np.array([[k // 2, k % 2, 0] for k in range(8)], float)   # zig-zag: bottom, top, bottom, ...
    tris = mk.strip_to_triangles(range(8))
    n = mk.face_normals(pos, tris)
    assert len(tris) == 6 and np.all(n[:, 2] < 0)                   # all clockwise, like the first
    assert np.all(mk.face_normals(pos, mk.strip_to_triangles([1, 0, 3, 2, 5, 4, 7, 6]))[:, 2] > 0)


def test_conversion_errors():
    with pytest.raises(InputError, match="triangle_strip"):
        mk.strip_to_triangles([0, -1, 2])
    with pytest.raises(InputError, match="line_loop"):
        mk.loop_to_lines([[0, 1], [1, 2]])


@pytest.mark.parametrize("call, arg", [
    (lambda: mk.sphere(-1), "depth"), (lambda: mk.sphere(20), "depth"), (lambda: mk.sphere(1, "cube"), "base"),
    (lambda: mk.sphere(1, radius=0), "radius"), (lambda: mk.sphere(1.5), "depth"),
    (lambda: mk.terrain(0), "n"), (lambda: mk.terrain(4, seed=-1), "seed"), (lambda: mk.terrain(4, octaves=0), "octaves"),
    (lambda: mk.terrain(4, height=float("nan")), "height"), (lambda: mk.plane(0), "size"),
    (lambda: mk.gasket3d(12), "depth"), (lambda: mk.colour_cube(-1), "size"),
])
def test_generator_errors(call, arg):
    with pytest.raises(InputError) as e:
        call()
    assert e.value.argument == arg


# -- OBJ ------------------------------------------------------------------------

CUBE_OBJ = """\
# a unit cube with normals and texture coordinates
o cube
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 0 1 0
vn -1 0 0
vn 1 0 0
s off
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 4/1/4 8/2/4 7/3/4 3/4/4
f 1/1/5 5/2/5 8/3/5 4/4/5
f 2/1/6 3/2/6 7/3/6 6/4/6
"""


def test_obj_cube_with_normals_and_uv(tmp_path):
    f = tmp_path / "cube.obj"
    f.write_text(CUBE_OBJ)
    m = load_obj(f)
    assert m.triangles.shape == (12, 3) and m.positions.shape == (24, 3) and m.name == "cube"
    assert_outward(m)
    assert m.uv.shape == (24, 2) and m.normals.shape == (24, 3)
    fn = mk.face_normals(m.positions, m.triangles, unit=True)
    assert np.allclose(m.normals[m.triangles[:, 0]], fn)


def test_obj_forms_negative_indices_and_fanning():
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0 2\nv 0 1 0\nvn 0 0 2\nf -4//1 -3//1 -2//1 -1//-1\nl 1 2 3\np 4\n"
    m = parse_obj(text)
    assert m.triangles.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.allclose(m.positions[2], [0.5, 0.5, 0])     # divided by w
    assert np.allclose(m.normals[:4], [0, 0, 1])           # normalised (face vertices)
    assert np.array_equal(m.normals[4:], np.zeros((4, 3)))  # vertices of lines and points only: zero
    assert m.lines.tolist() == [[4, 5], [5, 6]] and m.points.tolist() == [7]
    m2 = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n 3\n")     # a continued line
    assert m2.triangles.tolist() == [[0, 1, 2]] and np.allclose(m2.normals, [0, 0, 1])
    assert m2.uv is None


@pytest.mark.parametrize("text, line, match", [
    ("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "at least 3"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, "index 0"),
    ("v 0 0\n", 1, "3 to 4 numbers"),
    ("v 0 0 x\n", 1, "not a number"),
    ("v 0 0 nan\n", 1, "finite"),
    ("\n\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2 3\n", 6, "out of range"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2 3\n", 5, "mixes forms"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2/1 3/1\n", 4, "not an integer"),
    ("v 0 0 0\ncurv 0 1 1 2\n", 2, "unsupported"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", 4, "out of range"),
    ("v 0 0 0 0\n", 1, "non-zero"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n", 4, "malformed"),
])
def test_obj_errors_name_the_line(text, line, match):
    with pytest.raises(InputError, match=match) as e:
        parse_obj(text, source="bad.obj")
    assert e.value.argument == f"bad.obj:{line}"


def test_obj_file_errors(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_obj(tmp_path / "missing.obj")
    (tmp_path / "empty.obj").write_text("# nothing\nv 0 0 0\n")
    with pytest.raises(InputError, match="no faces"):
        load_obj(tmp_path / "empty.obj")
    (tmp_path / "zero.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nf 1//1 2//1 3//1\n")
    with pytest.raises(InputError, match="zero length"):
        load_obj(tmp_path / "zero.obj")


_obj_line = st.one_of(
    st.builds(lambda xs: "v " + " ".join(xs), st.lists(st.sampled_from(["0", "1", "-2.5", "1e3", "x", "nan", "0"]),
                                                       min_size=0, max_size=5)),
    st.builds(lambda xs: "vn " + " ".join(xs), st.lists(st.sampled_from(["0", "1", "-1"]), min_size=2, max_size=4)),
    st.builds(lambda xs: "vt " + " ".join(xs), st.lists(st.sampled_from(["0", "0.5", "1"]), min_size=0, max_size=4)),
    st.builds(lambda kw, cs: kw + " " + " ".join(cs), st.sampled_from(["f", "l", "p"]),
              st.lists(st.sampled_from(["1", "2", "3", "-1", "0", "4/1", "2//1", "3/1/1", "1/", "//", "9", "a"]),
                       min_size=0, max_size=6)),
    st.sampled_from(["# comment", "", "g group", "usemtl x", "s 1", "curv 0 1", "f 1 2 \\"]),
)


@given(st.lists(_obj_line, max_size=12))
def test_obj_parser_never_crashes(lines):
    """Any text gives a valid mesh or an InputError naming the file and line (never another exception)."""
    try:
        m = parse_obj("\n".join(lines), source="fuzz.obj")
    except InputError as e:
        assert e.argument.startswith("fuzz.obj")
        return
    m = mk.validate_mesh(m)
    if len(m.triangles):
        assert m.normals is not None and m.normals.shape == m.positions.shape
