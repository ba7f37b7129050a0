"""Sample tables: contents match the model, the disk cache hits, keys change with inputs, damage is rebuilt."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from lerobot_anydexrt import settings
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands import tables
from lerobot_anydexrt.hands.tables import sample_table, table_path

N = 2000


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv(settings.CACHE_DIR_ENV, str(tmp_path / "cache"))


def test_table_holds_float32_joints_tips_and_frames_from_the_model(hands):
    hand = hands["wuji"]
    table = sample_table(hand, n=N, seed=0)
    assert len(table) == N
    assert table.q.shape == (N, 20) and table.tips.shape == (N, 5, 3) and table.frames.shape == (N, 5, 3, 3)
    assert {table.q.dtype, table.tips.dtype, table.frames.dtype} == {np.dtype(np.float32)}
    tips, frames = hand.forward(table.q[:50].astype(np.float64))
    np.testing.assert_allclose(table.tips[:50], tips, atol=1e-5)
    np.testing.assert_allclose(table.frames[:50], frames, atol=1e-4)


def test_second_call_reads_the_cache(hands, monkeypatch):
    hand = hands["allegro"]
    first = sample_table(hand, "uniform", n=N, seed=5)
    assert table_path(hand, "uniform", N, 5).is_file()
    monkeypatch.setattr(tables, "build_table", lambda *a, **k: pytest.fail("rebuilt despite a valid cache"))
    second = sample_table(hand, "uniform", n=N, seed=5)
    for a, b in ((first.q, second.q), (first.tips, second.tips), (first.frames, second.frames)):
        np.testing.assert_array_equal(a, b)


def test_cache_key_follows_sampler_n_seed_headroom_and_spec(hands, write_spec):
    hand = hands["leap"]
    paths = {
        table_path(hand, s, n, seed, room)
        for s, n, seed, room in [
            ("human_like", N, 0, 0.0),
            ("uniform", N, 0, 0.0),
            ("human_like", N + 1, 0, 0.0),
            ("human_like", N, 1, 0.0),
            ("human_like", N, 0, 0.1),
        ]
    }
    assert len(paths) == 5
    assert all(p.parent == settings.cache_dir() / "hand_tables" for p in paths)
    a = sample_table(hand, n=N, seed=0)
    b = sample_table(hand, "uniform", n=N, seed=0)
    assert not np.allclose(a.q, b.q)


def test_spec_changes_change_the_key(hands):
    from dataclasses import replace

    from lerobot_anydexrt.hands import HandModel

    hand = hands["leap"]
    turned = HandModel(replace(hand.spec, base_rotation=(0.0, 0.0, 0.1)))
    assert table_path(hand, "human_like", N, 0) != table_path(turned, "human_like", N, 0)


@pytest.mark.parametrize("damage", ["garbage", "truncate", "flip"])
def test_damaged_cache_file_is_rebuilt(hands, caplog, damage):
    hand = hands["inspire"]
    good = sample_table(hand, n=N, seed=2)
    path = table_path(hand, "human_like", N, 2)
    data = bytearray(path.read_bytes())
    if damage == "garbage":
        data = bytearray(b"not a safetensors file")
    elif damage == "truncate":
        data = data[: len(data) // 2]
    else:
        data[-10] ^= 0xFF
    path.write_bytes(bytes(data))
    with caplog.at_level(logging.WARNING, logger="lerobot_anydexrt.hands.tables"):
        rebuilt = sample_table(hand, n=N, seed=2)
    assert "rebuilding" in caplog.text
    np.testing.assert_array_equal(rebuilt.tips, good.tips)
    assert path.read_bytes() != bytes(data)  # the cache file was replaced by a good one


def test_no_cache_builds_without_writing_and_keeps_the_thread_setting(hands):
    import torch

    hand = hands["xhand"]
    threads = torch.get_num_threads()
    table = sample_table(hand, n=100, seed=0, cache=False)
    assert len(table) == 100 and not table_path(hand, "human_like", 100, 0).exists()
    assert torch.get_num_threads() == threads
    np.testing.assert_array_equal(tables.build_table(hand, n=100, seed=0, threads=2).tips, table.tips)


def test_unknown_sampler_fails_before_building(hands):
    with pytest.raises(AnyDexRTError, match="unknown joint sampler"):
        sample_table(hands["xhand"], "random", n=N)
