import pytest
import torch as th


@pytest.fixture(autouse=True)
def _one_thread():
    """One torch thread per test, as SB3's tests run; the previous count is restored afterwards."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)
