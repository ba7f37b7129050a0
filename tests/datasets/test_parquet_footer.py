"""Footer rebuild of a Parquet file whose writer never closed: complete row groups back, a cut one left out."""

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from lerobot_anydexrt.datasets.parquet_footer import FooterError, repair


def _table(episode, n):
    rng = np.random.default_rng(episode)
    return pa.table(
        {
            "action": pa.FixedSizeListArray.from_arrays(pa.array(rng.random(n * 4, dtype=np.float32)), 4),
            "image": pa.array([{"bytes": rng.bytes(50), "path": None} for _ in range(n)]),
            "timestamp": pa.array(np.arange(n, dtype=np.float32) / 30),
            "episode_index": pa.array(np.full(n, episode, dtype=np.int64)),
        }
    )


def _unclosed(tmp_path, tables):
    """The bytes a killed writer leaves: every row group written, no footer."""
    path = tmp_path / "file-000.parquet"
    writer = pq.ParquetWriter(path, tables[0].schema, compression="snappy", use_dictionary=True)
    for t in tables:
        writer.write_table(t)
    data = path.read_bytes()
    writer.close()
    return path, data


PER_ROW = [4, 1, 1, 1, 1]  # action x4, image bytes, image path, timestamp, episode_index


def test_every_complete_row_group_is_readable_again(tmp_path):
    tables = [_table(0, 90), _table(1, 61)]
    path, data = _unclosed(tmp_path, tables)
    with pytest.raises(pa.ArrowInvalid):
        pq.read_metadata(pa.BufferReader(data))
    path.write_bytes(data)
    assert repair(path, tables[0].schema, PER_ROW) == 151
    assert pq.read_table(path).equals(pa.concat_tables(tables))


def test_a_row_group_cut_by_the_kill_is_left_out(tmp_path):
    tables = [_table(0, 90), _table(1, 61)]
    path, data = _unclosed(tmp_path, tables[:1])
    _, both = _unclosed(tmp_path, tables)
    for cut in (len(data) + 10, (len(data) + len(both)) // 2, len(both) - 3):
        path.write_bytes(both[:cut])
        assert repair(path, tables[0].schema, PER_ROW) == 90
        assert pq.read_table(path).equals(tables[0])


def test_not_parquet_is_refused(tmp_path):
    path = tmp_path / "x.parquet"
    path.write_bytes(b"garbage" * 10)
    with pytest.raises(FooterError):
        repair(path, _table(0, 1).schema, PER_ROW)
