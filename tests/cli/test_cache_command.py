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


def test_cache_compile_makes_the_kernels_ready():
    from polypus.mvf.fast.readiness import kernels_compiled

    done = runner.invoke(app, ["cache", "--compile"])
    assert done.exit_code == 0, done.output
    assert "the fast solver's kernels are ready" in done.output
    assert kernels_compiled() and kernels_compiled(cold=True)


def test_cache_compile_without_numba_is_an_input_error(monkeypatch):
    from polypus.mvf import registry

    monkeypatch.setattr(registry, "_fast_module", lambda: None)
    refused = runner.invoke(app, ["cache", "--compile"])
    assert refused.exit_code == 2 and "fast solver is not available" in refused.output
