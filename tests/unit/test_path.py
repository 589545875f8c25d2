from __future__ import annotations

import json

import numpy as np
import pytest

from flypath.path import PathFileError, as_chain, from_polyline, read_path, write_path


def test_from_polyline_uses_thirds():
    segs = from_polyline([[0, 0], [3, 0], [3, 6]])
    np.testing.assert_allclose(segs[1], [[3, 0], [3, 2], [3, 4], [3, 6]])
    assert as_chain(segs) is not None


def test_chain_with_a_gap_is_rejected():
    segs = from_polyline([[0, 0], [3, 0], [3, 6]])
    segs[1, 0] += 0.01
    with pytest.raises(PathFileError, match=r"segments\[1\]"):
        as_chain(segs)


def test_non_finite_rejected():
    segs = from_polyline([[0, 0], [3, 0]])
    segs[0, 1, 0] = np.nan
    with pytest.raises(PathFileError, match="NaN"):
        as_chain(segs)


def test_read_path_validates(tmp_path):
    f = tmp_path / "p.json"
    f.write_text("{not json")
    with pytest.raises(PathFileError, match="JSON"):
        read_path(f)
    f.write_text(json.dumps({"scenario": "x"}))
    with pytest.raises(PathFileError, match="planner: missing required key$"):
        read_path(f)


def test_write_refuses_nan(tmp_path):
    with pytest.raises(ValueError):
        write_path(tmp_path / "p.json", {"x": float("nan")})
