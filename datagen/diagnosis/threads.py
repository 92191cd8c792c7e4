"""Run BLAS single-threaded inside a diagnosis (when threadpoolctl is available).

Every dense problem a diagnosis solves is small (a 126 x 126 Ritz eigenproblem per stiffness
scale, 4 x 4 normal equations), where a threaded BLAS spends more time waking threads than
computing; on a machine whose cores are already busy, that overhead grew a 5 ms eigensolve
to a second in our measurements. Without threadpoolctl this is a no-op.
"""

from __future__ import annotations

from contextlib import contextmanager


@contextmanager
def single_thread_blas():
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield
