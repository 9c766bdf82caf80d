"""numba's on-disk cache for polypus's kernels, keyed on their sources' content instead of their path.

numba (0.68) files a kernel's compiled code under its source directory's
*path* (in-tree ``__pycache__``, or a user-wide directory named after a hash
of the path) and stamps it with its own file's content only. So a second
clone, a reinstall elsewhere or CI in a fresh directory recompiles every
kernel (about 40 processor-seconds for the trajectory driver's tree), and a
kernel whose callee in another file changed is loaded stale (a caller has
its callees' machine code compiled into it).

:func:`install` puts one locator first in numba's list. For a kernel whose
source lies in the polypus package it files the code under

    ``<root>/<group>-<digest>/``, ``<group>`` the kernel's package (``mvf.fast``),

``<digest>`` a SHA-256 over every ``.py`` file of that package (names and
bytes) and the numba, llvmlite, NumPy and Python versions; numba adds the
processor (name and features) and the function's bytecode to each entry's
key. A kernel calls only kernels of its own package, so any edit that could
change a compiled kernel gives a new digest and a clean directory: nothing
stale can load, and the same sources load from any clone. ``<root>`` is
``$NUMBA_CACHE_DIR/polypus`` if that is set, else ``$XDG_CACHE_HOME/polypus/numba``
or ``~/.cache/polypus/numba``.

* Size: each package keeps its :data:`KEEP` most recently used digests
  (about 4 MB each for ``mvf.fast``), and a digest used in the last hour
  is never removed; older ones are removed when a new
  one is made. ``polypus cache --clear`` removes them all.
* Concurrent processes: numba writes each file under a temporary name and
  renames it (atomic); two processes compiling the same kernel at once
  both compile, and the last index written wins (the other entry is
  compiled again by a later run, never loaded wrong).
* An unwritable root (read-only home): the locator declines and numba's own
  locators take over (in-tree ``__pycache__``, user-wide, else no cache).
* A numba without the private API used here (``numba.core.caching``'s
  ``_CacheLocator`` and ``CacheImpl._locator_classes``): nothing is
  installed, silently, and numba behaves as it always did.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import time
from functools import cache
from importlib import metadata
from pathlib import Path

#: The polypus package directory; kernels below it are filed by this module.
PACKAGE = Path(__file__).resolve().parent
#: Digests kept per kernel package (the current one included); a digest used in the last
#: :data:`IN_USE_s` is never removed (a process may still be saving kernels into it).
KEEP = 3
IN_USE_s = 3600.0


def cache_root() -> Path:
    """Where the kernels' compiled code is kept (see the module's docstring)."""
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    if numba_dir:
        return Path(numba_dir) / "polypus"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "polypus" / "numba"


def _versions() -> bytes:
    """The versions that the compiled code depends on besides the sources."""
    names = ("numba", "llvmlite", "numpy")
    return " ".join([metadata.version(n) for n in names] + [sys.version]).encode()


@cache
def package_digest(directory: Path) -> str:
    """SHA-256 (hex, 16 digits) of every ``.py`` file of ``directory`` and of :func:`_versions`."""
    h = hashlib.sha256(_versions())
    for f in sorted(directory.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def group_name(directory: Path) -> str:
    """``mvf.fast`` for ``<polypus>/mvf/fast``; ``polypus`` for the package's own directory."""
    rel = directory.relative_to(PACKAGE)
    return ".".join(rel.parts) or "polypus"


def kernel_directory(source: str | os.PathLike) -> Path | None:
    """The cache directory of a kernel defined in ``source``; None outside the polypus package."""
    directory = Path(source).resolve().parent
    if directory != PACKAGE and PACKAGE not in directory.parents:
        return None
    return cache_root() / f"{group_name(directory)}-{package_digest(directory)}"


def prune(current: Path, keep: int = KEEP, in_use_s: float = IN_USE_s) -> list[Path]:
    """Remove the least recently used digests of ``current``'s package beyond ``keep``; those removed.

    A digest's directory has its modification time set at each process's first use (:func:`_prepare`).
    """
    group = current.name.rsplit("-", 1)[0]
    try:
        siblings = [(d.stat().st_mtime, d) for d in current.parent.iterdir()
                    if d.is_dir() and d.name.rsplit("-", 1)[0] == group and d != current]
    except OSError:
        return []
    siblings.sort(reverse=True)
    now = time.time()
    removed = [d for used, d in siblings[max(keep - 1, 0):] if now - used > in_use_s]
    for d in removed:
        shutil.rmtree(d, ignore_errors=True)
    return removed


def may_hold_kernels(package: Path) -> bool:
    """Whether the cache directory of ``package``'s kernels (these sources) holds any index, without numba.

    False: nothing of these sources is compiled on this machine (no directory for their digest, or no
    index in it; or numba, llvmlite or NumPy is not installed), and numba need not be imported to
    know it (about 1.4 s on the 2-core machine). True: some kernel is, and :func:`compiled_here`
    must be asked which. Where the root is not writable, numba files the kernels itself, elsewhere:
    this says False there too (a small job then takes Clarabel, as before they were compiled).
    """
    try:
        directory = kernel_directory(package / "__init__.py")
    except metadata.PackageNotFoundError:
        return False
    return directory is not None and directory.is_dir() and any(directory.glob("*.nbi"))


@cache
def _prepare(directory: Path) -> bool:
    """Make ``directory`` (pruning its package's old digests when it is new) and check it is writable."""
    try:
        new = not directory.is_dir()
        directory.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=directory).close()
        os.utime(directory)  # its last use, for prune()
    except OSError:
        return False
    if new:
        prune(directory)
    return True


def entries() -> list[tuple[str, int, int]]:
    """``(directory name, files, bytes)`` of each digest under :func:`cache_root`."""
    root = cache_root()
    if not root.is_dir():
        return []
    out = []
    for d in sorted(root.iterdir()):
        if d.is_dir():
            files = [f for f in d.iterdir() if f.is_file()]
            out.append((d.name, len(files), sum(f.stat().st_size for f in files)))
    return out


def clear() -> int:
    """Remove every digest under :func:`cache_root`; the bytes freed."""
    freed = sum(size for _, _, size in entries())
    shutil.rmtree(cache_root(), ignore_errors=True)
    return freed


def compiled_here(dispatcher) -> bool:
    """Whether numba's cache holds ``dispatcher``'s machine code for this processor and these sources.

    True where some entry of its index has this machine's key (processor name
    and features) and the function's current bytecode hash: the next call
    loads instead of compiling (for a signature compiled before). False where
    the index is missing, stale or unreadable, or this numba lacks the private
    API read here (``Dispatcher._cache``, ``Cache._index_key``,
    ``IndexDataCacheFile._load_index``): then nothing is known to be compiled.
    """
    try:
        cache = dispatcher._cache
        codegen = dispatcher.targetctx.codegen()
        keys = cache._cache_file._load_index()
        return any(key == cache._index_key(key[0], codegen) for key in keys)
    except Exception:  # noqa: BLE001 -- any failure of the private API means "not known"
        return False


def _locator_class(caching):
    """A numba cache locator class built on ``caching._CacheLocator`` (numba is imported by then)."""

    class PolypusCacheLocator(caching._CacheLocator):
        """Files polypus's kernels by their package's content digest (module docstring)."""

        def __init__(self, py_func, directory: Path):
            self._lineno = py_func.__code__.co_firstlineno
            self._path = directory

        def ensure_cache_path(self):
            self._path.mkdir(parents=True, exist_ok=True)  # again before each save: it may have been cleared

        def get_cache_path(self):
            return str(self._path)

        def get_source_stamp(self):
            return self._path.name

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            directory = kernel_directory(py_file) if os.path.exists(py_file) else None
            if directory is None or not _prepare(directory):
                return None  # numba's own locators decide
            return cls(py_func, directory)

    return PolypusCacheLocator


def _impl_class(caching):
    """numba's ``CacheImpl`` (``_CacheImpl`` before 0.59), or None."""
    return getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)


def _supported(caching) -> bool:
    """Whether ``caching`` has the private API this module relies on, as it is in numba 0.57-0.68."""
    impl, base = _impl_class(caching), getattr(caching, "_CacheLocator", None)
    needed = ("ensure_cache_path", "get_cache_path", "get_source_stamp", "get_disambiguator", "from_function")
    return (isinstance(base, type) and all(hasattr(base, m) for m in needed)
            and isinstance(getattr(impl, "_locator_classes", None), list))


def install(caching=None) -> bool:
    """Put the content-keyed locator first in numba's list (once); False where numba is unknown to it.

    Call before the kernels are defined (their ``cache=True`` chooses a
    locator then). ``caching``: numba's ``numba.core.caching`` (a stand-in in tests).
    """
    if caching is None:
        try:
            from numba.core import caching
        except ImportError:
            return False
    if not _supported(caching):
        return False
    classes = _impl_class(caching)._locator_classes
    if any(getattr(c, "__name__", "") == "PolypusCacheLocator" for c in classes):
        return True
    classes.insert(0, _locator_class(caching))
    return True
