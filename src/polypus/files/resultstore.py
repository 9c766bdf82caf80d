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

Everything is read and written with pyarrow (imported where results are
stored, not by every command): a chunk is an Arrow table (one per batch, as
:func:`polypus.studies.sweep_rows.solve_batch_table` gives it) or a list of
row dictionaries, typed as ``pandas.DataFrame(rows)`` types them. The parts
are consolidated as Arrow tables (schemas unified by column name: a column a
part lacks is null there, an integer column meets a float one as floats).
"""

from __future__ import annotations

import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from .atomic import atomic_path

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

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
            import pyarrow.parquet as pq  # imported where results are stored, not by every command

            ids: set[str] = set()
            for f in self._files():
                ids.update(pq.ParquetFile(f).read(columns=[ID]).column(ID).to_pylist())
            self._ids = ids
        return set(self._ids)

    def append(self, rows: "pa.Table | Sequence[dict]") -> Path | None:
        """Write the rows whose id is not stored yet as a new part file.

        Parameters
        ----------
        rows : pyarrow.Table or sequence of dict
            One chunk of rows, each with a ``case_id``.

        Returns the part file, or ``None`` when every row was already stored.
        """
        import pyarrow.parquet as pq

        table = rows if hasattr(rows, "column_names") else _table_of_rows(rows)
        known = self.stored_ids()
        keep, seen = [], set()
        for i, cid in enumerate(table.column(ID).to_pylist() if len(table) else []):
            if cid not in known and cid not in seen:
                keep.append(i)
                seen.add(cid)
        if not keep:
            return None
        if len(keep) < len(table):
            table = table.take(keep)
        part = self.parts_dir / f"part-{uuid.uuid4().hex}.parquet"
        with atomic_path(part) as tmp:
            pq.write_table(table, tmp)
        assert self._ids is not None
        self._ids |= seen
        return part

    def read(self) -> pd.DataFrame:
        """Every stored row, once per case id (final file first, then parts)."""
        return self.read_table().to_pandas()

    def read_table(self, order: Sequence[str] | None = None) -> pa.Table:
        """Every stored row as one Arrow table, once per case id (final file first, then parts).

        Parameters
        ----------
        order : sequence of str, optional
            Case ids in the sweep's order; rows are sorted by it (unknown ids
            go last, in the order read).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        # ParquetFile, not pq.read_table: the latter imports pyarrow.dataset (and pandas), 0.6 s a first time.
        tables = [pq.ParquetFile(f).read().replace_schema_metadata(None) for f in self._files()]
        tables = [t for t in tables if len(t)]
        if not tables:
            return pa.table({ID: pa.array([], type=pa.large_string())})
        table = pa.concat_tables(tables, promote_options="permissive") if len(tables) > 1 else tables[0]
        ids = table.column(ID).to_pylist()
        first = {}
        for i, cid in enumerate(ids):
            first.setdefault(cid, i)
        rows = list(first.values())
        if order is not None:
            rank = {cid: i for i, cid in enumerate(order)}
            rows.sort(key=lambda i: rank.get(ids[i], len(rank)))
        return table if rows == list(range(len(table))) else table.take(rows)

    def consolidate(self, order: Sequence[str] | None = None) -> Path:
        """Write every row into the final file (atomically), then remove the parts.

        Parameters
        ----------
        order : sequence of str, optional
            Case ids in the sweep's order; rows are sorted by it (unknown
            ids go last).
        """
        import pyarrow.parquet as pq

        parts = self.part_files()
        if not parts and self.path.exists() and order is None:
            return self.path
        table = self.read_table(order)
        with atomic_path(self.path) as tmp:
            pq.write_table(table, tmp)
        for p in parts + sorted(self.parts_dir.glob(".part-*.tmp")):
            p.unlink(missing_ok=True)  # a .tmp is what a killed writer left: never a complete part
        if self.parts_dir.is_dir() and not any(self.parts_dir.iterdir()):
            self.parts_dir.rmdir()
        return self.path

    def _files(self) -> list[Path]:
        return ([self.path] if self.path.is_file() else []) + self.part_files()


def _table_of_rows(rows: Sequence[dict]) -> pa.Table:
    """Row dictionaries as an Arrow table, typed as ``pandas.DataFrame(rows).to_parquet`` types them."""
    import pandas as pd
    import pyarrow as pa

    return pa.Table.from_pandas(pd.DataFrame(list(rows)), preserve_index=False).replace_schema_metadata(None)
