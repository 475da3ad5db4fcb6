"""Small helpers shared by the package: argument checks and per-option indexing."""

import functools
from typing import Any

import numpy as np
import torch as th


def check_finite_float(name: str, value: Any, low: float | None = None, high: float | None = None) -> float:
    """
    Check that ``value`` is a finite real number, optionally in ``[low, high]``.

    :param name: Name of the parameter, used in the error message
    :param value: Value to check
    :param low: Inclusive lower bound (``None`` for no bound)
    :param high: Inclusive upper bound (``None`` for no bound)
    :return: ``value`` as a float
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {value!r} of type {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if low is not None and value < low or high is not None and value > high:
        low_txt = "-inf" if low is None else f"{low:g}"
        high_txt = "inf" if high is None else f"{high:g}"
        raise ValueError(f"{name} must be in [{low_txt}, {high_txt}], got {value:g}")
    return value


@functools.lru_cache(maxsize=16)
def _row_indices(batch: int, device: th.device) -> th.Tensor:
    return th.arange(batch, device=device)


def gather_options(values: th.Tensor, options: th.Tensor) -> th.Tensor:
    """
    Pick, for each row ``i`` of a batch, the entry of its own option ``options[i]``.

    :param values: Tensor of shape (batch, num_options) or (batch, num_options, dim)
    :param options: Integer tensor of shape (batch,)
    :return: Tensor of shape (batch,) or (batch, dim)
    """
    if not values.requires_grad:
        # rollout steps: one indexing op (the same entries) where gather takes five; with gradients gather stays, its
        # backward a scatter-add where indexing's is an accumulating index_put
        return values[_row_indices(values.shape[0], values.device), options.long()]
    index = options.long().view(-1, 1)
    if values.dim() == 3:
        return values.gather(1, index.unsqueeze(-1).expand(-1, 1, values.shape[-1])).squeeze(1)
    return values.gather(1, index).squeeze(1)
