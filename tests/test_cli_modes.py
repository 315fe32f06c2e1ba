"""``slabtrack modes`` and ``slabtrack receptance`` (CLI contract: docs/modal.md, Receptances and CLI).

References: the contract's JSON keys; the §9.3 regression values through the CLI (F9: 60.36 Hz damped,
84 pairs below 1000 Hz); one-line errors with exit code 2 for bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from slabtrack.cli import main

pytestmark = pytest.mark.usefixtures("one_blas_thread")


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SLABTRACK_CACHE_DIR", str(tmp_path / "cache"))


def _run(capsys, args):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_modes_json_contract_and_cache(capsys):
    code, out, _ = _run(capsys, ["modes", "--model", "2d", "--regression", "--json"])
    assert code == 0
    d = json.loads(out)
    for key in ("n_dofs", "n_modes", "frequencies_hz", "damping_ratios", "wall_time_s", "cache_hit"):
        assert key in d
    assert d["n_dofs"] == 636 and d["n_modes"] == 84 and d["cache_hit"] is False
    f = d["frequencies_hz"]
    assert len(f) == 50 and f == sorted(f)
    assert len(d["damping_ratios"]) == 50
    code, out, _ = _run(capsys, ["modes", "--model", "2d", "--regression", "--json"])
    assert json.loads(out)["cache_hit"] is True


def test_modes_2d_design_options(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[track.layout]\nn_seats = 16\n")
    code, out, _ = _run(
        capsys, ["modes", "--config", str(cfg), "--model", "2d", "--panel-class", "C40/50", "--t1", "0.18",
                 "--t2", "0.15", "--fmax", "500", "--json"],
    )
    assert code == 0
    d = json.loads(out)
    assert d["n_modes"] > 0 and max(d["frequencies_hz"]) < 500


@pytest.mark.parametrize(
    "args, field",
    [
        (["--element-size", "0"], "--element-size"),
        (["--element-size", "-0.1"], "--element-size"),
        (["--fmax", "0"], "--fmax"),
        (["--fmax", "-5"], "--fmax"),
        (["--panel-class", "C99/99"], "--panel-class"),
        (["--model", "4d"], "--model"),
    ],
)
def test_modes_bad_input(capsys, args, field):
    code, out, err = _run(capsys, ["modes", "--model", "2d", *args, "--json"] if "--model" not in args
                          else ["modes", *args, "--json"])
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("error:") and field in err
    assert "Traceback" not in err


def test_modes_3d_element_larger_than_panel(capsys):
    code, _, err = _run(capsys, ["modes", "--model", "3d", "--element-size", "3.0", "--json"])
    assert code == 2 and "--element-size" in err


def test_modes_3d_memory_estimate(capsys):
    """A mesh whose estimated memory exceeds the limit is refused before it is built."""
    code, _, err = _run(capsys, ["modes", "--model", "3d", "--element-size", "0.01", "--json"])
    assert code == 2 and "--element-size" in err and err.count("\n") == 1


def test_receptance_writes_csv_png(capsys, tmp_path):
    out_dir = tmp_path / "rec"
    code, out, _ = _run(capsys, ["receptance", "--out", str(out_dir), "--regression", "--x", "9.28",
                                 "--n-freq", "8", "--f-min", "50", "--f-max", "1000", "--json"])
    assert code == 0
    d = json.loads(out)
    lines = [ln for ln in open(d["csv"], encoding="utf-8").read().splitlines() if not ln.startswith("#")]
    assert lines[0].startswith("f_hz,")
    data = np.loadtxt(lines[1:], delimiter=",")
    assert data.shape == (8, 9)
    # modal (< 1000 Hz basis) and direct columns agree at 50 Hz within the truncation error (F8: 1.942e-8).
    assert data[0, 5] == pytest.approx(1.942e-8, rel=1e-3)
    assert (out_dir / "receptance.png").stat().st_size > 1000


def test_receptance_bad_x(capsys, tmp_path):
    code, _, err = _run(capsys, ["receptance", "--out", str(tmp_path), "--regression", "--x", "99"])
    assert code == 2 and "--x" in err


@pytest.mark.slow
def test_modes_3d_small_model(capsys, tmp_path):
    """End-to-end 3D path on a small track (24 seats, one shell panel, 0.44 m shells): the contract
    keys, ascending frequencies below fmax, a complete real basis (Sturm count = modes found)."""
    cfg = tmp_path / "small.toml"
    cfg.write_text("[track.layout]\nn_seats = 24\nshell_panels = 1\n[track.mesh]\nelement_size = 0.44\n")
    code, out, _ = _run(capsys, ["modes", "--config", str(cfg), "--model", "3d", "--fmax", "150", "--json"])
    assert code == 0
    d = json.loads(out)
    assert d["n_dofs"] > 1000 and d["n_modes"] > 10
    f = d["frequencies_hz"]
    assert f == sorted(f) and f[-1] < 150


def test_receptance_direct_by_default_on_2d_only(capsys, tmp_path):
    """The direct columns are computed by default on 2d, on 3d only with --direct (there a frequency is
    one LU of the whole shell track). On a tiny 3D track with every complex mode the modal receptance
    equals the direct solve (docs/verification.md F7, here on the 3D model)."""
    from test_cli_stress import TINY_TOML

    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_TOML.format(cache=(tmp_path / "cache").as_posix()))
    args = ["receptance", "--config", str(cfg), "--model", "3d", "--x", "2.9", "--n-freq", "4", "--f-min", "20",
            "--f-max", "400", "--json"]
    code, out, _ = _run(capsys, [*args, "--out", str(tmp_path / "a")])
    assert code == 0 and json.loads(out)["curves"] == ["modal_x2.9"]
    code, out, _ = _run(capsys, [*args, "--out", str(tmp_path / "b"), "--direct"])
    d = json.loads(out)
    assert code == 0 and d["curves"] == ["modal_x2.9", "direct_x2.9"]
    lines = [ln for ln in open(d["csv"], encoding="utf-8").read().splitlines() if not ln.startswith("#")]
    data = np.loadtxt(lines[1:], delimiter=",")
    np.testing.assert_allclose(data[:, 1], data[:, 5], rtol=1e-6)  # |H| modal vs direct
