"""report.mcap's chunks are compressed with dense zstd parameters (``dense_zstd``), and only
report.mcap's: fid simulate's MCAP and any other mcap Writer keep zstandard's default, byte
for byte. The dense output is ordinary zstd (the readers in tests/report and tests/io read
report.mcap; here zstandard's decoder gives back the chunk)."""

import threading

import numpy as np
import zstandard

from fid.report._mcap_common import dense_zstd


def _floats() -> bytes:
    # a smooth decaying series' float64 bytes, like the blocks of /fid/signals
    t = np.arange(200_000) * 0.01
    return (np.sin(0.7 * t) * np.exp(-t / 500) + 2).tobytes()


def test_dense_only_inside_the_block_and_this_thread():
    import mcap.writer as mw

    data = _floats()
    with dense_zstd():
        dense = mw.zstandard.compress(data)
        seen = {}
        other = threading.Thread(target=lambda: seen.update(z=mw.zstandard.compress(data)))
        other.start()
        other.join()
    after = mw.zstandard.compress(data)
    assert after == zstandard.compress(data)  # outside: zstandard's own, byte for byte
    assert seen["z"] == after  # another thread meanwhile: the default too
    assert zstandard.ZstdDecompressor().decompress(dense, max_output_size=len(data)) == data
    # the point of it: 6 % smaller here, 8.5 % on report.mcap's blocks at 1e5 samples
    assert len(dense) < 0.97 * len(after)


def test_nested_blocks_restore_the_default():
    import mcap.writer as mw

    data = _floats()
    with dense_zstd():
        with dense_zstd():
            pass
        inner = mw.zstandard.compress(data)
    assert inner != zstandard.compress(data)  # still dense after the inner block
    assert mw.zstandard.compress(data) == zstandard.compress(data)
