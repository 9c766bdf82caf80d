"""`polypus cache`: the compiled kernels' directories, and --clear."""

from typer.testing import CliRunner

from polypus.cli import app

runner = CliRunner()


def test_cache_lists_the_digests_and_clear_removes_them(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    digest = tmp_path / "polypus" / "mvf.fast-0123456789abcdef"
    digest.mkdir(parents=True)
    (digest / "drivers.solve_chunk-51.py311.nbi").write_bytes(b"x" * 2_000_000)
    shown = runner.invoke(app, ["cache"])
    assert shown.exit_code == 0, shown.output
    assert "mvf.fast-0123456789abcdef  1 files  2.0 MB" in shown.output
    cleared = runner.invoke(app, ["cache", "--clear"])
    assert cleared.exit_code == 0 and "2.0 MB" in cleared.output
    assert not (tmp_path / "polypus").exists()
    assert "0 digest(s)" in runner.invoke(app, ["cache"]).output
