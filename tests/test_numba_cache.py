"""The content-keyed cache of the compiled kernels (polypus.numba_cache)."""

import os
import subprocess
import sys
import time
import types
import warnings
from pathlib import Path

import pytest
from numba.core import caching  # imported before any test sets NUMBA_CACHE_DIR (numba reads it once)

from polypus import numba_cache

SRC = Path(__file__).resolve().parents[1] / "src"


def test_the_root_follows_numba_cache_dir_then_xdg_then_home(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nb"))
    assert numba_cache.cache_root() == tmp_path / "nb" / "polypus"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert numba_cache.cache_root() == tmp_path / "xdg" / "polypus" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert numba_cache.cache_root() == tmp_path / "home" / ".cache" / "polypus" / "numba"


def _package(root: Path, **files: str) -> Path:
    root.mkdir(parents=True)
    for name, text in files.items():
        (root / f"{name}.py").write_text(text)
    return root


def test_the_digest_is_the_content_of_the_whole_package_not_its_path(tmp_path):
    a = _package(tmp_path / "clone1" / "fast", ipm="x = 1\n", drivers="y = 2\n")
    b = _package(tmp_path / "clone2" / "fast", ipm="x = 1\n", drivers="y = 2\n")
    callee_edited = _package(tmp_path / "clone3" / "fast", ipm="x = 3\n", drivers="y = 2\n")
    assert numba_cache.package_digest(a) == numba_cache.package_digest(b)
    # a change to a callee's file changes every kernel's directory, the driver's included
    assert numba_cache.package_digest(callee_edited) != numba_cache.package_digest(a)


def test_kernels_of_the_package_are_filed_by_package_and_digest(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    fast = numba_cache.PACKAGE / "mvf" / "fast"
    d = numba_cache.kernel_directory(fast / "drivers.py")
    assert d.parent == tmp_path / "polypus"
    assert d.name == f"mvf.fast-{numba_cache.package_digest(fast)}"
    assert numba_cache.kernel_directory(fast / "ipm.py") == d
    assert numba_cache.kernel_directory(tmp_path / "elsewhere.py") is None


def test_the_solver_kernels_use_the_content_keyed_directory():
    from polypus.mvf.fast.drivers import solve_chunk

    # the name: the root is the one of the process's first import, whatever a test sets since
    expected = numba_cache.kernel_directory(solve_chunk.py_func.__code__.co_filename)
    assert Path(solve_chunk._cache.cache_path).name == expected.name


@pytest.mark.parametrize("variable", ["NUMBA_CACHE_DIR", "HOME"])
def test_an_unwritable_root_leaves_the_choice_to_numba(monkeypatch, tmp_path, variable):
    (tmp_path / "a-file").write_text("")
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv(variable, str(tmp_path / "a-file"))  # no directory can be made under a file
    numba_cache.install()
    kernel = numba_cache.PACKAGE / "mvf" / "fast" / "warm.py"
    func = types.SimpleNamespace(__code__=compile("0", str(kernel), "eval"))
    ours, *numbas = caching.CacheImpl._locator_classes
    assert ours.__name__ == "PolypusCacheLocator" and ours.from_function(func, str(kernel)) is None
    # numba's own locators then decide, as without polypus (here: a writable __pycache__ or none)
    chosen = [loc for loc in (c.from_function(func, str(kernel)) for c in numbas) if loc is not None]
    assert chosen and type(chosen[0]) in numbas


def test_an_unknown_numba_is_left_as_it_is_and_nothing_is_said():
    old = types.SimpleNamespace()  # no _CacheLocator, no CacheImpl
    odd = types.SimpleNamespace(_CacheLocator=type("L", (), {}), CacheImpl=types.SimpleNamespace(_locator_classes=()))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert numba_cache.install(old) is False
        assert numba_cache.install(odd) is False
    assert caught == []
    assert odd.CacheImpl._locator_classes == ()


def test_install_puts_one_locator_first():
    classes = list(caching.CacheImpl._locator_classes)
    fake = types.SimpleNamespace(_CacheLocator=caching._CacheLocator,
                                 CacheImpl=types.SimpleNamespace(_locator_classes=classes[1:]))
    assert numba_cache.install(fake) and numba_cache.install(fake)
    names = [c.__name__ for c in fake.CacheImpl._locator_classes]
    assert names[0] == "PolypusCacheLocator" and names.count("PolypusCacheLocator") == 1
    assert numba_cache.install() and caching.CacheImpl._locator_classes[0].__name__ == "PolypusCacheLocator"


def test_prune_keeps_the_recently_used_digests(tmp_path):
    now = time.time()
    dirs = []
    for i, age_h in enumerate([0, 2, 3, 4, 5, 0.5]):
        d = tmp_path / f"mvf.fast-{i:016x}"
        d.mkdir()
        os.utime(d, (now - 3600 * age_h,) * 2)
        dirs.append(d)
    other = tmp_path / "geometry-0000000000000000"
    other.mkdir()
    os.utime(other, (now - 3600 * 9,) * 2)
    removed = numba_cache.prune(dirs[0], keep=3, in_use_s=3600)
    # kept: the current one and the two most recently used (0.5 h, 2 h); the 3-5 h old ones go,
    # another package's digest stays
    assert sorted(removed) == sorted(dirs[2:5])
    assert {p.name for p in tmp_path.iterdir()} == {dirs[0].name, dirs[5].name, dirs[1].name, other.name}
    # one used within the hour is never removed, whatever its rank
    assert numba_cache.prune(dirs[0], keep=1, in_use_s=3600) == [dirs[1]]


_PROBE = ("import numpy as np; from polypus.geometry import prism_kernel as pk; "
          "pk.prism_closest(np.zeros((2, 3)), np.array([[0.,0.],[1.,0.],[0.,1.]]), 0.1); "
          "print(sum(pk._compiled().stats.cache_hits.values()))")


def test_a_second_process_loads_the_kernel_that_the_first_compiled(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(SRC))
    first = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    second = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    assert first.stdout.split()[-1] == "0"  # compiled
    (digest,) = (tmp_path / "polypus").iterdir()
    assert digest.name == f"geometry-{numba_cache.package_digest(numba_cache.PACKAGE / 'geometry')}"
    assert any(f.suffix == ".nbi" for f in digest.iterdir())
    assert second.stdout.split()[-1] == "1"  # loaded


def test_an_absent_or_empty_kernel_directory_says_nothing_is_compiled(monkeypatch, tmp_path):
    """may_hold_kernels answers from the digest's directory alone: False where it is absent or holds no
    index, True once an index is there (then numba itself is asked which kernels it holds)."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    fast = numba_cache.PACKAGE / "mvf" / "fast"
    assert not numba_cache.may_hold_kernels(fast)
    d = numba_cache.kernel_directory(fast / "drivers.py")
    d.mkdir(parents=True)
    assert not numba_cache.may_hold_kernels(fast)
    (d / "drivers.solve_chunk-58.py311.nbi").write_bytes(b"")
    assert numba_cache.may_hold_kernels(fast)


def test_a_small_auto_job_on_a_fresh_machine_takes_clarabel_without_importing_numba(tmp_path):
    """On a machine with no kernel cached, `polypus reproduce`'s choice costs no numba import (about 1.4 s)."""
    code = ("import sys; from polypus.mvf.registry import solver_for_job; "
            "print(solver_for_job('auto', 1000), 'numba' in sys.modules)")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["clarabel", "False"]
