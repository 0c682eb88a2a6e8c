"""The 3D scene loader (workbench.scene3d.loader): every example loads, the
file means what docs/scenes3d.md says, and bad files give errors naming the key."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import SceneError
from workbench.scene3d import Material, Object, Scene, meshes as mk, transforms as tf
from workbench.scene3d import camera as cam
from workbench.scene3d.loader import load_scene, parse_scene

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples" / "3d").glob("*.toml"))


def test_examples_exist():
    names = {p.stem for p in EXAMPLES}
    assert {"cube", "sphere", "gasket", "terrain", "overlap", "shadow"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_loads(path):
    s = load_scene(path)
    assert isinstance(s, Scene) and s.objects and s.source == str(path)
    for o in s.objects:
        m = mk.validate_mesh(o.mesh, o.name)
        assert len(m.triangles) or len(m.lines) or len(m.points)
        assert o.model.shape == (4, 4) and abs(tf.determinant3(o.model)) > 0
        if o.mesh.normals is not None:
            assert o.mesh.normals.shape == o.mesh.positions.shape
    assert s.camera.view.shape == (4, 4) and s.camera.projection.shape == (4, 4)
    x, y, w, h = s.viewport.rect()
    assert 0 <= x and 0 <= y and x + w <= s.viewport.width + 1e-9 and y + h <= s.viewport.height + 1e-9


def test_cube_example_animates():
    s = load_scene(ROOT / "examples/3d/cube.toml")
    assert s.animation is not None and s.animation.degrees_per_frame == 10 and s.animation.frames == 36
    assert s.objects[0].mesh.colours is not None and s.objects[0].material.use_vertex_colours and not s.lights


def test_shadow_example():
    s = load_scene(ROOT / "examples/3d/shadow.toml")
    (sh,) = s.shadows
    caster = [o for o in s.objects if o.casts_shadow]
    assert len(caster) == 1
    p = tf.apply(sh.matrix @ caster[0].model, caster[0].mesh.positions)
    assert np.allclose(p[:, 1], 1e-3)                       # on the floor, lifted by the offset


def test_overlap_example_is_cyclic():
    """At each crossing of bar k and bar k+1 (in the view's xy), bar k is nearer the eye (larger z)."""
    s = load_scene(ROOT / "examples/3d/overlap.toml")
    bars = [o for o in s.objects if o.name.startswith("bar")]
    assert len(bars) == 3

    def centre_line(o):
        p = o.mesh.positions
        return (p[0] + p[3]) / 2, (p[1] + p[2]) / 2

    for k in range(3):
        (a0, a1), (b0, b1) = centre_line(bars[k]), centre_line(bars[(k + 1) % 3])
        A = np.array([a1[:2] - a0[:2], b0[:2] - b1[:2]]).T
        t, u = np.linalg.solve(A, b0[:2] - a0[:2])
        assert 0 < t < 1 and 0 < u < 1
        za, zb = (a0 + t * (a1 - a0))[2], (b0 + u * (b1 - b0))[2]
        assert za > zb + 0.3, (k, za, zb)
    tri = [o for o in s.objects if "triangle" in o.name]
    z = [o.mesh.positions[:, 2] for o in tri]
    assert np.ptp(z[0]) == 0 and z[1].min() < z[0][0] < z[1].max()      # penetrates


def test_python_build_matches_the_file():
    data = {"camera": {"eye": [1, 2, 5], "at": [0, 0, 0]},
            "projection": {"kind": "perspective", "fovy": 50, "near": 0.5, "far": 50},
            "viewport": {"width": 200, "height": 100},
            "objects": [{"mesh": "sphere", "depth": 2, "material": {"colour": [1, 0, 0], "ks": 0.5, "shininess": 8},
                         "transform": [{"scale": 2}, {"rotate": 30, "axis": [0, 0, 1]}, {"translate": [1, 0, 0]}]}]}
    s = parse_scene(data)
    model = tf.compose(tf.translate(1, 0, 0), tf.rotate_z(30), tf.scale(2))
    py = Scene(camera=s.camera, viewport=s.viewport,
               objects=[Object(mk.sphere(2), model, Material(ambient=(0.1, 0, 0), diffuse=(0.8, 0, 0),
                                                            specular=(0.5, 0.5, 0.5), shininess=8.0,
                                                            use_vertex_colours=False))])
    assert np.allclose(s.objects[0].model, py.objects[0].model)
    assert s.objects[0].material == py.objects[0].material
    assert np.allclose(s.camera.view, cam.look_at([1, 2, 5], [0, 0, 0], [0, 1, 0]))
    assert np.allclose(s.camera.projection, cam.perspective(50, 2.0, 0.5, 50))
    assert s.viewport.rect() == (0, 0, 200, 100) and not s.camera.orthographic


def test_transform_list_applies_in_the_order_written():
    s = parse_scene({"objects": [{"mesh": "cube", "transform": [
        {"scale": [2, 1, 1]}, {"rotate_z": 90}, {"translate": [5, 0, 0]}]}]})
    # (1, 0, 0) -> scale (2, 0, 0) -> rotate (0, 2, 0) -> translate (5, 2, 0)
    assert np.allclose(tf.apply(s.objects[0].model, [[1, 0, 0]]), [[5, 2, 0]])
    s2 = parse_scene({"objects": [{"mesh": "cube", "transform": [
        {"rotate": {"angle": 90, "axis": [0, 0, 1], "point": [1, 1, 0]}},
        {"shear": {"theta": 45}}, {"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3], [0, 0, 0, 1]]}]}]})
    M = tf.translate(0, 0, 3) @ tf.shear_angle(45) @ tf.rotate(90, [0, 0, 1], [1, 1, 0])
    assert np.allclose(s2.objects[0].model, M)


_num = st.floats(-5, 5, allow_nan=False).map(lambda x: round(x, 3))
_ops = st.one_of(
    st.builds(lambda v: ({"translate": v}, tf.translate(v)), st.lists(_num, min_size=3, max_size=3)),
    st.builds(lambda a, ax: ({"rotate": a, "axis": ax}, tf.rotate(a, ax)), _num,
              st.lists(_num, min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)),
    st.builds(lambda a: ({"rotate_y": a}, tf.rotate_y(a)), _num),
    st.builds(lambda f: ({"scale": f}, tf.scale(f)), st.lists(_num.filter(lambda x: abs(x) > 0.1), min_size=3, max_size=3)),
    st.builds(lambda h: ({"shear": {"xz": h}}, tf.shear(xz=h)), _num),
)


@given(st.lists(_ops, max_size=5))
def test_transform_list_property(ops):
    """For any list, the model matrix is the product of the entries' matrices, last written leftmost."""
    s = parse_scene({"objects": [{"mesh": "plane", "transform": [t for t, _ in ops]}]})
    expect = tf.compose(*[m for _, m in reversed(ops)])
    assert np.allclose(s.objects[0].model, expect)
    o = s.objects[0]
    p = tf.apply(o.model, o.mesh.positions)
    n = mk.face_normals(p, o.mesh.triangles)
    normal = np.linalg.inv(o.model[:3, :3]).T @ [0.0, 1.0, 0.0]   # the normal matrix's image of +y
    assert np.all(n @ normal > 0), "front faces stay counter-clockwise (rewound after a reflection)"


def test_reflection_rewinds_triangles():
    s = parse_scene({"objects": [{"mesh": "sphere", "depth": 1, "transform": [{"scale": [-1, 1, 1]}]},
                                 {"mesh": "sphere", "depth": 1, "transform": [{"scale": [-1, -1, 1]}]}]})
    flipped, rotated = s.objects
    for o in (flipped, rotated):
        p = tf.apply(o.model, o.mesh.positions)
        n = mk.face_normals(p, o.mesh.triangles)
        assert np.all(np.einsum("ij,ij->i", n, p[o.mesh.triangles].mean(1)) > 0)   # still outward
    assert not np.array_equal(flipped.mesh.triangles, mk.sphere(1).triangles)
    assert np.array_equal(rotated.mesh.triangles, mk.sphere(1).triangles)     # det > 0: untouched


def test_letterbox_and_stretch():
    base = {"projection": {"kind": "perspective", "aspect": 1.0}, "viewport": {"width": 400, "height": 200},
            "objects": [{"mesh": "cube"}]}
    s = parse_scene(base)
    assert s.viewport.rect() == (100, 0, 200, 200)
    st = copy.deepcopy(base)
    st["viewport"]["aspect"] = "stretch"
    assert parse_scene(st).viewport.rect() == (0, 0, 400, 200)
    o = {"projection": {"kind": "orthographic", "left": -1, "right": 1, "bottom": -2, "top": 2},
         "viewport": {"width": 100, "height": 100}, "objects": [{"mesh": "cube"}]}
    so = parse_scene(o)
    assert so.viewport.rect() == (25, 0, 50, 100) and so.camera.orthographic


def test_vrp_camera_and_axonometric_camera():
    s = parse_scene({"camera": {"vrp": [0, 0, 5], "vpn": [0, 0, 1], "vup": [0, 1, 0]}, "objects": [{"mesh": "cube"}]})
    assert np.allclose(s.camera.view, cam.look_at([0, 0, 5], [0, 0, 0]))
    a = parse_scene({"camera": {"at": [1, 0, 0], "distance": 8},
                     "projection": {"kind": "isometric", "left": -3, "right": 3, "bottom": -3, "top": 3},
                     "objects": [{"mesh": "cube"}]})
    assert np.allclose(a.camera.eye, np.array([1, 0, 0]) + 8 / np.sqrt(3))
    assert np.allclose(tf.apply(a.camera.view, [a.camera.eye, [1, 0, 0]]), [[0, 0, 0], [0, 0, -8]])
    assert np.allclose(a.camera.view, cam.look_at(a.camera.eye, [1, 0, 0], [0, 1, 0]))


def test_inline_primitives_and_materials():
    s = parse_scene({
        "materials": [{"name": "m", "colour": "#ff8000", "kd": 0.5, "ks": 0.25, "specular_colour": [1, 0, 0]}],
        "lights": [{"kind": "spot", "position": [0, 5, 0], "direction": [0, -1, 0], "cutoff": 20, "exponent": 4},
                   {"kind": "ambient", "colour": [0.2, 0.2, 0.2]},
                   {"kind": "distant", "direction": [0, 0, -1], "colour": [0.5, 0.5, 0.5]}],
        "shading": {"model": "toon", "reflection": "blinn", "cull": "off", "depth_precision": "fixed16",
                    "silhouette": [0, 0, 0]},
        "objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 2, 0]],
                     "triangle_strip": [0, 1, 3, 2], "triangle_fan": [[0, 1, 2], [4, 0, 1]],
                     "line_loop": [0, 1, 2], "line_strip": [2, 3, 4], "lines": [[0, 4]], "points": [4, 0],
                     "colours": [[1, 0, 0]] * 5, "polygon_mode": "line", "point_size": 3,
                     "material": "m"}]})
    m = s.objects[0].mesh
    assert m.triangles.tolist() == [[0, 1, 3], [3, 1, 2], [0, 1, 2], [4, 0, 1]]
    assert m.lines.tolist() == [[0, 4], [2, 3], [3, 4], [0, 1], [1, 2], [2, 0]]
    assert m.points.tolist() == [4, 0] and m.normals.shape == (5, 3)
    mat = s.objects[0].material
    assert mat.diffuse == pytest.approx((0.5, 0.5 * 128 / 255, 0)) and mat.specular == (0.25, 0, 0)
    assert mat.use_vertex_colours is False
    assert [l.kind for l in s.lights] == ["spot", "ambient", "distant"]
    assert s.shading == "toon" and s.reflection == "blinn" and s.cull == "off"
    assert s.depth_precision == "fixed16" and s.silhouette == (0, 0, 0)
    assert s.objects[0].polygon_mode == "line" and s.objects[0].point_size == 3


def test_obj_relative_to_the_scene_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "s.toml").write_text('[[objects]]\nmesh = "obj"\nfile = "sub/tri.obj"\n')
    s = load_scene(tmp_path / "s.toml")
    assert s.objects[0].mesh.triangles.tolist() == [[0, 1, 2]] and s.name == "s"
    (tmp_path / "bad.toml").write_text('[[objects]]\nmesh = "obj"\nfile = "sub/none.obj"\n')
    with pytest.raises(SceneError, match=r"objects\[0\].file"):
        load_scene(tmp_path / "bad.toml")
    (tmp_path / "sub" / "bad.obj").write_text("v 0 0 0\nf 1 2 3\n")
    (tmp_path / "bad2.toml").write_text('[[objects]]\nmesh = "obj"\nfile = "sub/bad.obj"\n')
    with pytest.raises(SceneError, match=r"bad.obj:2"):
        load_scene(tmp_path / "bad2.toml")


def test_file_level_errors(tmp_path):
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "none.toml")
    (tmp_path / "x.toml").write_text("camera = [")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(tmp_path / "x.toml")


CUBE = {"mesh": "cube"}
BAD = [
    # (scene dict, key named, words in the message)
    ({"objects": [CUBE], "camra": {}}, "camra", "did you mean 'camera'"),
    ({"objects": [{"mesh": "sphere", "radus": 2}]}, "objects[0].radus", "did you mean 'radius'"),
    ({"objects": [{"mesh": "sphere", "depth": -1}]}, "objects[0].depth", "[0,"),
    ({"objects": [{"mesh": "sphere", "depth": 2.5}]}, "objects[0].depth", "integer"),
    ({"objects": [{"mesh": "sphere", "base": "cube"}]}, "objects[0].base", "unknown base"),
    ({"objects": [{"mesh": "teapot"}]}, "objects[0].mesh", "unknown mesh"),
    ({"objects": [{"name": "x"}]}, "objects[0].mesh", "missing"),
    ({"objects": [{"mesh": "cube", "colour": [1, 0, 0]}]}, "objects[0].colour", "material key"),
    ({"objects": [CUBE, CUBE, {"mesh": "cube", "transform": [{"translate": [0, 0, 0]},
                                                            {"rotate": 30, "axis": [0, 0, 0]}]}]},
     "objects[2].transform[1].axis", "non-zero vector"),
    ({"objects": [{"mesh": "cube", "transform": [{"rotate": {"angle": 30, "axis": [0, 0, 0]}}]}]},
     "objects[0].transform[0].rotate.axis", "non-zero"),
    ({"objects": [{"mesh": "cube", "transform": [{"rotate": 30}]}]}, "objects[0].transform[0].axis", "missing"),
    ({"objects": [{"mesh": "cube", "transform": [{"rotate": {"angle": 30}, "axis": [0, 1, 0]}]}]},
     "objects[0].transform[0].axis", "inside it"),
    ({"objects": [{"mesh": "cube", "transform": [{}]}]}, "objects[0].transform[0]", "got none"),
    ({"objects": [{"mesh": "cube", "transform": [{"scale": [1, 0, 1]}]}]}, "objects[0].transform[0].scale", "non-zero"),
    ({"objects": [{"mesh": "cube", "transform": [{"translate": [1, 2]}]}]}, "objects[0].transform[0].translate", "3 numbers"),
    ({"objects": [{"mesh": "cube", "transform": [{"translate": [1, 2, 3], "scale": 2}]}]}, "objects[0].transform[0]", "exactly one"),
    ({"objects": [{"mesh": "cube", "transform": [{"tranlate": [1, 2, 3]}]}]}, "objects[0].transform[0].tranlate", "did you mean 'translate'"),
    ({"objects": [{"mesh": "cube", "transform": [{"shear": {"xy": 1, "yx": 1}}]}]}, "objects[0].transform[0].shear", "singular"),
    ({"objects": [{"mesh": "cube", "transform": [{"shear": {"theta": 0}}]}]}, "objects[0].transform[0].shear.theta", "(0, 180)"),
    ({"objects": [{"mesh": "cube", "transform": [{"matrix": [[1, 0, 0, 0]] * 3 + [[0, 0, 1, 1]]}]}]},
     "objects[0].transform[0].matrix", "affine"),
    ({"objects": [{"mesh": "cube", "transform": "up"}]}, "objects[0].transform", "array of tables"),
    ({"objects": [{"mesh": "cube", "polygon_mode": "wire"}]}, "objects[0].polygon_mode", "fill, line, point"),
    ({"objects": [{"mesh": "cube", "point_size": 0}]}, "objects[0].point_size", "positive"),
    ({"objects": [{"mesh": "cube", "casts_shadow": 1}]}, "objects[0].casts_shadow", "true or false"),
    ({"objects": [{"mesh": "cube", "material": "gold"}]}, "objects[0].material", "no material named"),
    ({"objects": [{"mesh": "cube", "material": {"kd": -1}}]}, "objects[0].material.kd", ">= 0"),
    ({"objects": [{"mesh": "cube", "material": {"colour": [1, 0]}}]}, "objects[0].material.colour", "[r, g, b]"),
    ({"objects": [{"mesh": "cube", "material": {"colour": "#12345"}}]}, "objects[0].material.colour", "#rrggbb"),
    ({"objects": [{"mesh": "obj"}]}, "objects[0].file", "OBJ file"),
    ({"objects": [{"mesh": "terrain", "n": 0}]}, "objects[0].n", "[1,"),
    ({"objects": [{"mesh": "cube", "faceted": "yes"}]}, "objects[0].faceted", "true or false"),
    ({"objects": [{"vertices": [[0, 0, 0]]}]}, "objects[0]", "at least one of"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0]], "points": [0]}]}, "objects[0].vertices[1]", "3 numbers"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": [[0, 1, 3]]}]},
     "objects[0].triangles", "out of range"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": [[0, 1]]}]},
     "objects[0].triangles", "index lists"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangle_strip": [0, 1, 9]}]},
     "objects[0].triangle_strip", "out of range"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangle_fan": [0, 1, -2]}]},
     "objects[0].triangle_fan", ">= 0"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": [[0, 1, 2]], "colours": [[1, 0, 0]]}]},
     "objects[0].colours", "one colour per vertex"),
    ({"objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": [[0, 1, 2]],
                   "normals": [[0, 0, 1], [0, 0, 0], [0, 0, 1]]}]}, "objects[0].normals[1]", "non-zero"),
    ({"objects": [CUBE], "camera": {"eye": [0, 0, 5], "at": [0, 0, 0], "up": [0, 0, 1]}}, "camera.up", "parallel"),
    ({"objects": [CUBE], "camera": {"eye": [1, 1, 1], "at": [1, 1, 1]}}, "camera.at", "coincides"),
    ({"objects": [CUBE], "camera": {"eye": [0, 0, 5], "vpn": [0, 0, 1]}}, "camera", "not both"),
    ({"objects": [CUBE], "camera": {"vrp": [0, 0, 5], "vpn": [0, 0, 0]}}, "camera.vpn", "non-zero"),
    ({"objects": [CUBE], "camera": {"eye": [0, 0, "5"]}}, "camera.eye", "finite numbers"),
    ({"objects": [CUBE], "camera": {"eye": [0, 0, 5]},
      "projection": {"kind": "isometric", "left": -1, "right": 1, "bottom": -1, "top": 1}}, "camera.eye", "fixes the view"),
    ({"objects": [CUBE], "camera": {"distance": -1},
      "projection": {"kind": "dimetric", "left": -1, "right": 1, "bottom": -1, "top": 1}}, "camera.distance", "positive"),
    ({"objects": [CUBE], "projection": {"kind": "fisheye"}}, "projection.kind", "perspective"),
    ({"objects": [CUBE], "projection": {"fovy": 180}}, "projection.fovy", "(0, 180)"),
    ({"objects": [CUBE], "projection": {"fovy": 60, "near": 0}}, "projection.near", "positive"),
    ({"objects": [CUBE], "projection": {"near": 2, "far": 1}}, "projection.far", "greater than near"),
    ({"objects": [CUBE], "projection": {"kind": "perspective", "left": -1}}, "projection.left", "kind = 'perspective'"),
    ({"objects": [CUBE], "projection": {"kind": "frustum", "left": -1, "right": 1, "bottom": -1}}, "projection.top", "missing"),
    ({"objects": [CUBE], "projection": {"kind": "orthographic", "left": 1, "right": -1, "bottom": -1, "top": 1}},
     "projection.left", "less than right"),
    ({"objects": [CUBE], "projection": {"kind": "oblique", "theta": 180, "left": -1, "right": 1, "bottom": -1, "top": 1}},
     "projection.theta", "(0, 180)"),
    ({"objects": [CUBE], "projection": {"kind": "isometric", "alpha": 3, "left": -1, "right": 1, "bottom": -1, "top": 1}},
     "projection.alpha", "unknown key"),
    ({"objects": [CUBE], "projection": {"kind": "trimetric", "alpha": 100, "left": -1, "right": 1, "bottom": -1, "top": 1}},
     "projection.alpha", "[-90, 90]"),
    ({"objects": [CUBE], "viewport": {"width": 0}}, "viewport.width", "[1, 32768]"),
    ({"objects": [CUBE], "viewport": {"aspect": "fit"}}, "viewport.aspect", "letterbox, stretch"),
    ({"objects": [CUBE], "background": [1, 1]}, "background", "[r, g, b]"),
    ({"objects": [CUBE], "background": [1, -1, 0]}, "background", ">= 0"),
    ({"objects": [CUBE], "shading": {"model": "gourad"}}, "shading.model", "did you mean 'gouraud'"),
    ({"objects": [CUBE], "shading": {"reflection": "cook"}}, "shading.reflection", "phong, blinn"),
    ({"objects": [CUBE], "shading": {"cull": "both"}}, "shading.cull", "off, back, front"),
    ({"objects": [CUBE], "shading": {"depth_precision": "fixed32"}}, "shading.depth_precision", "fixed24"),
    ({"objects": [CUBE], "shading": {"silhouette": [2, 0]}}, "shading.silhouette", "[r, g, b]"),
    ({"objects": [CUBE], "materials": [{"colour": [1, 0, 0]}]}, "materials[0].name", "non-empty string"),
    ({"objects": [CUBE], "materials": [{"name": "a"}, {"name": "a"}]}, "materials[1].name", "duplicate"),
    ({"objects": [CUBE], "materials": [{"name": "a", "shininess": -2}]}, "materials[0].shininess", ">= 0"),
    ({"objects": [CUBE], "lights": [{"kind": "laser"}]}, "lights[0].kind", "ambient, point, spot, distant"),
    ({"objects": [CUBE], "lights": [{"kind": "point"}]}, "lights[0].position", "missing"),
    ({"objects": [CUBE], "lights": [{"kind": "distant", "direction": [0, 0, 0]}]}, "lights[0].direction", "non-zero"),
    ({"objects": [CUBE], "lights": [{"kind": "distant", "position": [0, 0, 0], "direction": [0, 0, -1]}]},
     "lights[0].position", "unknown key"),
    ({"objects": [CUBE], "lights": [{"kind": "spot", "position": [0, 0, 0], "direction": [0, 0, -1], "cutoff": 120}]},
     "lights[0].cutoff", "(0, 90]"),
    ({"objects": [CUBE], "lights": [{"position": [0, 0, 0], "attenuation": [0, 1, 0]}]}, "lights[0].attenuation", "a > 0"),
    ({"objects": [CUBE], "lights": [{"position": [0, 0, 0], "colour": [1, 1]}]}, "lights[0].colour", "[r, g, b]"),
    ({"objects": [{"mesh": "cube", "casts_shadow": True}], "lights": [{"position": [0, 5, 0]}],
      "shadows": [{"light": 1, "plane": [0, 1, 0, 0]}]}, "shadows[0].light", "[0, 0]"),
    ({"objects": [{"mesh": "cube", "casts_shadow": True}], "lights": [{"kind": "ambient"}],
      "shadows": [{"light": 0, "plane": [0, 1, 0, 0]}]}, "shadows[0].light", "ambient light"),
    ({"objects": [{"mesh": "cube", "casts_shadow": True}], "shadows": [{"light": 0, "plane": [0, 1, 0, 0]}]},
     "shadows[0].light", "no [[lights]]"),
    ({"objects": [CUBE], "lights": [{"position": [0, 5, 0]}], "shadows": [{"light": 0, "plane": [0, 1, 0, 0]}]},
     "shadows[0]", "casts_shadow"),
    ({"objects": [{"mesh": "cube", "casts_shadow": True}], "lights": [{"position": [0, 5, 0]}],
      "shadows": [{"light": 0, "plane": [0, 0, 0, 1]}]}, "shadows[0].plane", "zero normal"),
    ({"objects": [{"mesh": "cube", "casts_shadow": True}], "lights": [{"position": [0, 0, 0]}],
      "shadows": [{"light": 0, "plane": [0, 1, 0, 0], "offset": 0}]}, "shadows[0].light", "lies on the plane"),
    ({"objects": [{"mesh": "cube", "casts_shadow": True}], "lights": [{"position": [0, 5, 0]}],
      "shadows": [{"light": 0, "plane": [0, 1, 0]}]}, "shadows[0].plane", "4 numbers"),
    ({"objects": [CUBE], "animation": {"axis": [0, 0, 0]}}, "animation.axis", "non-zero"),
    ({"objects": [CUBE], "animation": {"frames": 0}}, "animation.frames", "[1, 10000]"),
    ({"objects": [CUBE], "animation": {"speed": 3}}, "animation.speed", "unknown key"),
    ({"objects": {"mesh": "cube"}}, "objects", "array of tables"),
    ({"objects": [CUBE], "viewport": 3}, "viewport", "must be a table"),
    ({"objects": [CUBE], "name": 3}, "name", "string"),
]


@pytest.mark.parametrize("data, key, words", BAD, ids=[f"{k}-{n}" for n, (_, k, _) in enumerate(BAD)])
def test_bad_scene_names_the_key(data, key, words):
    with pytest.raises(SceneError) as e:
        parse_scene(copy.deepcopy(data))
    assert e.value.argument == key, str(e.value)
    assert words in str(e.value), str(e.value)


def _fenced(lang):
    text = (ROOT / "docs" / "scenes3d.md").read_text()
    return text.split(f"```{lang}\n", 1)[1].split("```", 1)[0]


def test_docs_example_loads(tmp_path):
    import tomllib

    s = parse_scene(tomllib.loads(_fenced("toml")))
    assert s.name == "demo" and len(s.objects) == 3 and len(s.shadows) == 1 and s.animation.frames == 36
    assert s.shading == "phong" and s.reflection == "blinn" and s.silhouette == (0.0, 0.0, 0.0)
    ns: dict = {}
    exec(_fenced("python"), ns)
    py = ns["scene"]
    assert np.allclose(py.objects[0].model, s.objects[0].model)
    assert np.allclose(py.camera.view, s.camera.view) and np.allclose(py.camera.projection, s.camera.projection)
