"""A process whose spawned child registers a named semaphore and is killed before it can
unregister it (what Ctrl-C does to a campaign's workers), for tests/test_interrupt.py.

    python tests/tracker_worker.py quiet|plain

``quiet`` starts multiprocessing's resource tracker as the local cluster does
(:func:`harness.cluster._start_quiet_resource_tracker`); ``plain`` as Python does.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def child(q: "mp.Queue[int]") -> None:
    lock = mp.get_context("spawn").Semaphore(1)  # a named semaphore, registered
    q.put(1)
    time.sleep(60)
    del lock


if __name__ == "__main__":
    if sys.argv[1] == "quiet":
        from harness.cluster import _start_quiet_resource_tracker

        _start_quiet_resource_tracker()
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=child, args=(queue,))
    proc.start()
    queue.get(timeout=60)
    proc.kill()
    proc.join()
    sys.stderr.write("parent done\n")
    sys.stderr.flush()
    os._exit(0)
