"""The thread limit reaches every BLAS / OpenMP pool (numpy's and scipy's too), not only torch."""
import numpy as np
import scipy.linalg  # noqa: F401 (loads scipy's BLAS, a pool of its own)
import torch

from laeutils.pipeline import runtime


def test_configure_sets_every_pool_to_one_thread():
    np.dot(np.ones((64, 64)), np.ones((64, 64)))  # make sure the BLAS pools are loaded
    before = torch.get_num_threads()
    try:
        runtime.configure(1)
        pools = runtime.pool_threads()
        assert pools, "threadpoolctl found no BLAS/OpenMP pool"
        assert set(pools.values()) == {1}, pools
        assert torch.get_num_threads() == 1
    finally:
        runtime.configure(before)
