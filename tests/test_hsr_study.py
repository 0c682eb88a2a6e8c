"""The depth-precision study (workbench.studies.depth_precision), run small."""

from __future__ import annotations

import json

from workbench.studies import depth_precision


def test_depth_precision_trends(tmp_path):
    table = depth_precision.run(tmp_path, size=48)
    assert (tmp_path / "depth_precision.png").stat().st_size > 1000
    assert json.loads((tmp_path / "depth_precision.json").read_text())["error"] == table["error"]
    e = table["error"]
    for p in depth_precision.PRECISIONS:  # worse as near/far grows
        assert all(a <= b + 1e-9 for a, b in zip(e[p], e[p][1:])), (p, e[p])
    assert all(x == 0 for x in e["float64"]), e
    assert all(a >= b for a, b in zip(e["fixed16"], e["fixed24"])), e
    assert e["fixed16"][0] == 0 and e["fixed16"][-1] > 0.9          # fine at 1e2, lost at 1e6
    assert e["fixed24"][2] == 0 and e["fixed24"][-1] > 0.3          # fine to 1e4, failing at 1e6
    assert e["fixed16"][-2] > e["fixed24"][-2]
    # float32 on standard window depth (crowded near 1) is no better than 24-bit fixed
    assert all(abs(a - b) <= 0.05 for a, b in zip(e["float32"], e["fixed24"])), e
