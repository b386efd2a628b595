"""Boundary curves: the paper's loops, file round trips, and clear errors for bad polylines."""

import math

import numpy as np
import pytest
import torch

from deepcurrents.geometry.biot_savart import biot_savart, loops_to_segments
from deepcurrents.geometry.curves import (
    Boundary,
    BoundaryError,
    borromean_rings,
    hopf_link,
    load_polyline_file,
    save_polyline_txt,
    trefoil,
)


def test_paper_loops_have_100_vertices_and_the_published_first_point():
    assert [lp.shape for lp in trefoil()] == [(100, 3)]
    assert torch.allclose(trefoil()[0][0], torch.tensor([0.0, -1 / 6, 0.0], dtype=torch.float64))
    assert torch.allclose(hopf_link()[1][0], torch.tensor([0.9, 0.0, 0.0], dtype=torch.float64))
    assert len(borromean_rings()) == 3


def test_alpha_has_the_papers_scale_at_the_center_of_a_circle():
    # ∫ dℓ × (y − x)/|y − x|³ at the centre of a counter-clockwise unit circle is −2π ẑ; the paper scales by 1e-3.
    b = Boundary.from_config("circle", n=2000, radius=1.0)
    a = biot_savart(torch.zeros(1, 3, dtype=torch.float64), b.segments(torch.float64))[0]
    assert torch.allclose(a, torch.tensor([0, 0, -2 * math.pi * 1e-3], dtype=torch.float64), rtol=1e-5)


def test_a_boundary_too_large_for_memory_is_refused_before_it_is_built(monkeypatch):
    """boundary.n of 10⁹ would fill the machine while its loops are built (and its Biot–Savart blocks need ~30
    fp32 values per segment): refused first, naming the key and the loop count; a size that fits is built."""
    from deepcurrents.utils import memory
    from deepcurrents.utils.memory import OutOfMemoryEstimate

    monkeypatch.setattr(memory, "available_memory_bytes", lambda: 2 * 2**30)
    with pytest.raises(OutOfMemoryEstimate, match=r"3 loop\(s\) of boundary.n=1000000000 vertices.*lower boundary.n"):
        Boundary.from_config("borromean", n=10**9)
    # 1 GiB usable / (30 × 4 bytes per segment) ≈ 8.9e6 segments: three loops of 3e6 do not fit, one loop does
    with pytest.raises(OutOfMemoryEstimate):
        Boundary.from_config("borromean", n=3 * 10**6)
    assert [lp.shape[0] for lp in Boundary.from_config("circle", n=3 * 10**6).loops] == [3 * 10**6]


def test_txt_and_npy_round_trip(tmp_path):
    loops = hopf_link(20)
    save_polyline_txt(loops, tmp_path / "hopf.txt")
    back = load_polyline_file(tmp_path / "hopf.txt")
    assert len(back) == 2 and all(torch.allclose(a, b) for a, b in zip(loops, back))
    closed = np.stack([np.concatenate([lp.numpy(), lp.numpy()[:1]]) for lp in loops])
    np.save(tmp_path / "hopf.npy", closed)
    back = load_polyline_file(tmp_path / "hopf.npy")
    assert torch.allclose(loops_to_segments(back), loops_to_segments(loops))


def _write(tmp_path, rows, name="c.txt"):
    p = tmp_path / name
    p.write_text("\n".join(" ".join(str(v) for v in r) if r is not None else "" for r in rows) + "\n")
    return p


SQUARE = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]


@pytest.mark.parametrize("rows,message", [
    (SQUARE, "not closed"),
    ([(0, 0, 0), (1, 0, 0), (0, 0, 0)], "at least 3"),
    (SQUARE[:2] + [("nan", 0, 0)] + SQUARE[3:] + SQUARE[:1], "NaN"),
    (SQUARE[:2] + [SQUARE[1]] + SQUARE[2:] + SQUARE[:1], "repeated"),
    ([(0, 0), (1, 0), (0, 0)], "3 coordinates"),
    ([("a", "b", "c")], "not a row of numbers"),
], ids=["open", "too-few", "nan", "repeated", "2d", "text"])
def test_bad_polyline_files_give_clear_errors(tmp_path, rows, message):
    p = _write(tmp_path, rows)
    with pytest.raises(BoundaryError, match=message) as e:
        load_polyline_file(p)
    assert str(p) in str(e.value)


def test_open_loop_can_be_closed_on_request(tmp_path):
    p = _write(tmp_path, SQUARE)
    (loop,) = load_polyline_file(p, close=True)
    assert loop.shape == (4, 3)


def test_unknown_name_missing_file_and_bad_type(tmp_path):
    with pytest.raises(BoundaryError, match="unknown boundary 'trefoyl'.*trefoil"):
        Boundary.from_config("trefoyl")
    with pytest.raises(BoundaryError, match="does not exist"):
        load_polyline_file(tmp_path / "nope.txt")
    (tmp_path / "c.obj").write_text("v 0 0 0\n")
    with pytest.raises(BoundaryError, match="unsupported"):
        load_polyline_file(tmp_path / "c.obj")
    (tmp_path / "bad.npy").write_bytes(b"not numpy")
    with pytest.raises(BoundaryError, match="not a readable"):
        load_polyline_file(tmp_path / "bad.npy")


from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(alphabet=st.sampled_from(list("0123456789.-+eE naNinf\n\t,#x")), max_size=300))
def test_fuzzed_txt_files_fail_only_with_boundary_errors(tmp_path, text):
    p = tmp_path / "fuzz.txt"
    p.write_text(text)
    try:
        loops = load_polyline_file(p, close=bool(len(text) % 2))
    except BoundaryError:
        return
    for lp in loops:  # whatever is accepted is a usable loop
        assert lp.shape[0] >= 3 and lp.shape[1] == 3 and torch.isfinite(lp).all()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400))
def test_fuzzed_npy_files_fail_only_with_boundary_errors(tmp_path, data):
    p = tmp_path / "fuzz.npy"
    p.write_bytes(b"\x93NUMPY" + data if len(data) % 2 else data)
    try:
        load_polyline_file(p)
    except BoundaryError:
        pass
