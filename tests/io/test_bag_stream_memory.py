"""Reading a bag takes the same memory whatever its length.

``open_bag`` (with its verify pass) and ``read_messages`` (decoded with the package's
typestore) read an MCAP bag of 1 MiB chunks one chunk at a time: the peak of the Python
allocations while a bag four times as long is read is that of the short one (the reader's
chunk indexes are a few hundred bytes a chunk). A reader that kept the messages it has
passed on would show here at once (the long bag's raw messages alone are some 10 MB).
"""
from __future__ import annotations

import gc
import tracemalloc

import pytest

from hoist_estimator.io.bags import BagWriter, open_bag, read_messages
from hoist_estimator.io.typestore import build_typestore, make_message

T0_NS = 1_765_000_000_000_000_000
FRAME = "ps_pin1/" + "x" * 500   # about 600 bytes a message: 1 MiB chunks of some 1 800
SHORT = 4_000   # messages: three chunks
LONG = 4 * SHORT


def _write(path, n: int) -> None:
    ts = build_typestore()
    with BagWriter(path, typestore=ts) as bag:
        bag.add_topic("/crane/ps/load_pin", "LoadPin", qos="sensor")
        for k in range(n):
            t_ns = T0_NS + k * 10_000_000   # 100 Hz
            bag.write("/crane/ps/load_pin", t_ns,
                      make_message(ts, "LoadPin", t_ns, FRAME, crane="ps", sensor_id=1,
                                   pin_force=1.0e6 + k))


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("stream_memory")
    out = {}
    for n in (SHORT, LONG):
        out[n] = root / f"pins_{n}"
        _write(out[n], n)
    return out


def _peak_reading(path) -> tuple[int, int]:
    """(messages read, peak of the Python allocations while reading [bytes])."""
    ts = build_typestore()
    gc.collect()
    tracemalloc.start()
    try:
        open_bag(path)
        n = 0
        last = None
        for _, _, msg in read_messages(path, typestore=ts):
            n += 1
            last = msg.pin_force
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert last == 1.0e6 + n - 1
    return n, peak


def test_reading_peak_does_not_grow_with_the_bag(bags):
    for _ in read_messages(bags[SHORT], typestore=build_typestore()):   # imports, caches
        pass
    n_short, short = _peak_reading(bags[SHORT])
    n_long, long = _peak_reading(bags[LONG])
    assert (n_short, n_long) == (SHORT, LONG)
    assert open_bag(bags[LONG]).message_count == LONG
    # four times the messages, the same peak (10 % and 256 KiB for the allocator's noise)
    assert long <= 1.10 * short + 2**18, (short, long)
