"""The time limit on a log's work in a worker thread (rumbo.batch.deadline): code that
swallows the first Expired is stopped by the next, and nothing is left to fire afterwards."""

from __future__ import annotations

import threading
import time

from rumbo.batch.deadline import Expired, deadline


def _in_a_thread(work, timeout: float = 10.0):
    box: list = []
    worker = threading.Thread(target=lambda: box.append(work()), daemon=True)
    worker.start()
    worker.join(timeout)
    assert not worker.is_alive(), "the work was not stopped"
    return box[0]


def test_work_that_swallows_the_first_expiry_is_stopped_by_the_next():
    def work():
        swallowed = 0
        try:
            with deadline(0.05):
                while True:
                    try:
                        while True:
                            time.sleep(0.001)
                    except Expired:  # as a bare except in a parser would, once
                        if swallowed:
                            raise
                        swallowed += 1
        except Expired:
            return swallowed

    assert _in_a_thread(work) == 1


def test_work_that_ends_in_time_is_not_interrupted_later():
    def work():
        with deadline(0.05):
            total = sum(range(1000))
        time.sleep(0.3)  # past the limit and several repeats: nothing arrives
        return total

    assert _in_a_thread(work) == 499500
