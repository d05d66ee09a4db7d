"""How long one call takes: the measurement behind every "inference under 1 ms" test."""
import time

import numpy as np


def call_times(fn, n: int = 200) -> np.ndarray:
    """Seconds taken by each of n calls of fn(), after one warm-up call."""
    fn()
    out = np.empty(n)
    for i in range(n):
        t = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t
    return out
