"""Sweep results that are never lost and never duplicated.

Rows arrive in chunks (one finished batch of cases). Each chunk is written as
its own Parquet part file in ``<results>.parquet.parts/``, atomically (a
temporary file renamed into place), so a part is either complete or absent.
At the end the parts and any earlier final file are consolidated, atomically,
into ``<results>.parquet``, one row per case id, and the parts are removed.

Resuming is reading the ids already stored (final file plus parts) and
skipping them. A crash at any point leaves only whole files; duplicates that a
crash between two steps could leave (a part already consolidated but not yet
removed) are dropped by case id when reading.
"""

from __future__ import annotations

import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from .atomic import atomic_path

if TYPE_CHECKING:
    import pandas as pd

ID = "case_id"


class ResultStore:
    """Append-only Parquet store of sweep rows keyed by ``case_id``.

    Parameters
    ----------
    path : path
        The final Parquet file; the parts live in ``<path>.parts/``.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.parts_dir = self.path.with_name(self.path.name + ".parts")
        self._ids: set[str] | None = None

    def part_files(self) -> list[Path]:
        """Complete part files, oldest first (temporary files are ignored)."""
        if not self.parts_dir.is_dir():
            return []
        parts = [p for p in self.parts_dir.glob("part-*.parquet")]
        return sorted(parts, key=lambda p: (p.stat().st_mtime_ns, p.name))

    def stored_ids(self) -> set[str]:
        """Ids of every case already stored (final file and parts)."""
        if self._ids is None:
            import pandas as pd  # half a second: imported where results are stored, not by every command

            ids: set[str] = set()
            for f in self._files():
                ids.update(pd.read_parquet(f, columns=[ID])[ID].tolist())
            self._ids = ids
        return set(self._ids)

    def append(self, rows: Sequence[dict]) -> Path | None:
        """Write the rows whose id is not stored yet as a new part file.

        Returns the part file, or ``None`` when every row was already stored.
        """
        known = self.stored_ids()
        fresh, seen = [], set()
        for row in rows:
            if row[ID] not in known and row[ID] not in seen:
                fresh.append(row)
                seen.add(row[ID])
        if not fresh:
            return None
        import pandas as pd

        part = self.parts_dir / f"part-{uuid.uuid4().hex}.parquet"
        with atomic_path(part) as tmp:
            pd.DataFrame(fresh).to_parquet(tmp, index=False)
        assert self._ids is not None
        self._ids |= seen
        return part

    def read(self) -> pd.DataFrame:
        """Every stored row, once per case id (final file first, then parts)."""
        import pandas as pd

        frames = [pd.read_parquet(f) for f in self._files()]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame({ID: pd.Series([], dtype=str)})
        df = pd.concat(frames, ignore_index=True)
        return df.drop_duplicates(subset=ID, keep="first").reset_index(drop=True)

    def consolidate(self, order: Sequence[str] | None = None) -> Path:
        """Write every row into the final file (atomically), then remove the parts.

        Parameters
        ----------
        order : sequence of str, optional
            Case ids in the sweep's order; rows are sorted by it (unknown
            ids go last).
        """
        parts = self.part_files()
        if not parts and self.path.exists() and order is None:
            return self.path
        df = self.read()
        if order is not None and len(df):
            rank = {cid: i for i, cid in enumerate(order)}
            df = (df.assign(_rank=df[ID].map(rank).fillna(len(rank)))
                    .sort_values("_rank", kind="stable").drop(columns="_rank").reset_index(drop=True))
        with atomic_path(self.path) as tmp:
            df.to_parquet(tmp, index=False)
        for p in parts + sorted(self.parts_dir.glob(".part-*.tmp")):
            p.unlink(missing_ok=True)  # a .tmp is what a killed writer left: never a complete part
        if self.parts_dir.is_dir() and not any(self.parts_dir.iterdir()):
            self.parts_dir.rmdir()
        return self.path

    def _files(self) -> list[Path]:
        return ([self.path] if self.path.is_file() else []) + self.part_files()
