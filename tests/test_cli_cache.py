"""``slabtrack cache path|list|clear`` (docs/user_guide.md, Cache) and the cache folder named on first
use.  The entries are made by a real modal basis of a 24-seat 2D track (≈ 1 s), so the files listed are
those the modal cache writes (``modal-<key>.npz``, slabtrack.modal.cache)."""

from __future__ import annotations

import json

import pytest

from slabtrack.cli import main


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("SLABTRACK_CACHE_DIR", str(folder))
    cfg = tmp_path / "small.toml"
    cfg.write_text("[track.layout]\nn_seats = 24\nshell_panels = 1\n")
    return folder, cfg


def test_path_names_the_folder_and_its_source(capsys, cache, tmp_path):
    folder, _ = cache
    code, out, _ = run(capsys, "cache", "path")
    assert code == 0 and out.strip() == str(folder)
    code, out, _ = run(capsys, "cache", "path", "--json")
    assert json.loads(out) == {"path": str(folder), "source": "SLABTRACK_CACHE_DIR", "exists": False}
    own = tmp_path / "own.toml"
    own.write_text(f'[modal]\ncache_dir = "{tmp_path / "elsewhere"}"\n')
    code, out, _ = run(capsys, "cache", "path", "--config", str(own), "--json")
    assert json.loads(out)["path"] == str(tmp_path / "elsewhere") and json.loads(out)["source"] == "modal.cache_dir"


def test_first_use_announced_then_listed_and_cleared(capsys, cache):
    folder, cfg = cache
    code, _, err = run(capsys, "modes", "--model", "2d", "--config", str(cfg), "--json")
    assert code == 0 and f"modal bases are cached in {folder}" in err
    code, _, err = run(capsys, "modes", "--model", "2d", "--config", str(cfg), "--json")
    assert code == 0 and "cached in" not in err  # only on first use
    code, out, _ = run(capsys, "cache", "list", "--json")
    listing = json.loads(out)
    files = sorted(p.name for p in folder.iterdir() if p.name.startswith("modal-"))
    assert code == 0 and listing["n_entries"] == 1 and listing["size_bytes"] == sum((folder / f).stat().st_size for f in files)
    assert sorted(p.rsplit("/", 1)[-1] for p in listing["entries"][0]["files"]) == files
    code, out, err = run(capsys, "cache", "clear")
    assert code == 2 and "pass --yes" in err and sorted(p.name for p in folder.iterdir() if p.name.startswith("modal-")) == files
    (folder / "notes.txt").write_text("mine")
    code, out, _ = run(capsys, "cache", "clear", "--older-than-days", "1", "--yes", "--json")
    assert code == 0 and json.loads(out)["n_deleted"] == 0  # the entry is minutes old
    code, out, _ = run(capsys, "cache", "clear", "--yes", "--json")
    assert code == 0 and json.loads(out)["n_deleted"] == 1
    assert [p.name for p in folder.iterdir() if p.is_file()] == ["notes.txt"]  # nothing else is deleted


def test_quiet_does_not_announce(capsys, cache):
    _, cfg = cache
    code, _, err = run(capsys, "--quiet", "modes", "--model", "2d", "--config", str(cfg), "--json")
    assert code == 0 and err == ""


@pytest.mark.parametrize("value", ["-1", "nan", "inf"])
def test_bad_older_than(capsys, cache, value):
    code, out, err = run(capsys, "cache", "clear", "--older-than-days", value, "--yes")
    assert code == 2 and out == "" and err.startswith("error: --older-than-days:") and err.count("\n") == 1
