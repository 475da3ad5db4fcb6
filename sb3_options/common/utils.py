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


def check_bool(name: str, value: Any) -> bool:
    """
    :param name: Name of the parameter, used in the error message
    :param value: Value to check: a Python or numpy bool
    :return: ``value`` as a bool
    """
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


#: The last release with the keywords that ``drop_removed_keywords`` and ``reject_removed_keywords`` know of
LAST_RELEASE_WITH_REMOVED = "0.1.0"


def drop_removed_keywords(owner: str, saved: dict[str, Any], removed: dict[str, Any]) -> dict[str, Any]:
    """
    A saved configuration without the keywords that sb3-options removed after ``LAST_RELEASE_WITH_REMOVED``. Every
    model saved by that release carries them at the value that changed nothing, which is dropped; any other value
    cannot be reproduced without the removed code, so it is an error naming the release that can load it.

    :param owner: What takes the keywords (``OptionCriticPolicy``, ...), named in the error
    :param saved: The saved keywords and their values
    :param removed: Each removed keyword and the value of it that changed nothing
    :return: ``saved`` without the removed keywords (a copy)
    :raises ValueError: where ``saved`` has a removed keyword at another value (a ValueError, not a TypeError: SB3's
        ``load`` turns a TypeError raised while unpickling its data into a warning and goes on)
    """
    for key, neutral in removed.items():
        if key in saved and saved[key] != neutral:
            raise ValueError(
                f"This model was saved with {owner}({key}={saved[key]!r}), which sb3-options removed after "
                f"{LAST_RELEASE_WITH_REMOVED}: load it with sb3-options {LAST_RELEASE_WITH_REMOVED}"
            )
    return {key: value for key, value in saved.items() if key not in removed}


def reject_removed_keywords(owner: str, given: dict[str, Any], removed: dict[str, Any]) -> None:
    """
    :param owner: What takes the keywords, named in the error
    :param given: Keywords given to build it
    :param removed: The keywords that sb3-options removed after ``LAST_RELEASE_WITH_REMOVED``
    :raises TypeError: where ``given`` has one of them, whatever its value, as for any unknown keyword
    """
    for key in removed:
        if key in given:
            raise TypeError(
                f"{owner} got an unexpected keyword argument {key!r}: sb3-options removed it after {LAST_RELEASE_WITH_REMOVED}"
            )


def clip_grad_norm(parameters: list[th.nn.Parameter], max_norm: float, one_group: bool) -> th.Tensor:
    """
    ``th.nn.utils.clip_grad_norm_(parameters, max_norm)``: the same operations (the 2-norm of each gradient by torch's
    foreach norm, their 2-norm, the gradients scaled by ``min(max_norm / (norm + 1e-6), 1)``), hence the same numbers,
    without the grouping by device and dtype and the checks torch's function repeats on every call, where the caller
    knows the parameters form one group (about two fifths of the clipping's time on a small policy).

    :param parameters: The parameters whose gradients to clip
    :param max_norm: Largest total norm of the gradients
    :param one_group: Whether the parameters all share one device (CPU or CUDA) and one dtype; else torch's function
    :return: The total norm of the gradients before clipping
    """
    if not one_group:
        return th.nn.utils.clip_grad_norm_(parameters, max_norm)
    grads = [p.grad for p in parameters if p.grad is not None]
    if not grads:
        return th.tensor(0.0)
    with th.no_grad():
        total_norm = th.linalg.vector_norm(th.stack(th._foreach_norm(grads, 2.0)), 2.0)
        th._foreach_mul_(grads, th.clamp(max_norm / (total_norm + 1e-6), max=1.0))
    return total_norm


def forms_one_group(parameters: list[th.nn.Parameter]) -> bool:
    """:return: Whether the parameters share one device, CPU or CUDA, and one dtype (see :func:`clip_grad_norm`)"""
    return len({(p.device, p.dtype) for p in parameters}) == 1 and parameters[0].device.type in ("cpu", "cuda")


@functools.lru_cache(maxsize=16)
def row_indices(batch: int, device: th.device) -> th.Tensor:
    """``th.arange(batch)`` on ``device``, made once per batch size and device (shared by every caller: read only)."""
    # a normal tensor even when first made in a rollout's inference mode: the update indexes with it too
    with th.inference_mode(False):
        return th.arange(batch, device=device)


@functools.lru_cache(maxsize=16)
def row_numbers(batch: int) -> np.ndarray:
    """``np.arange(batch)``, made once per batch size (read-only: shared by every caller)."""
    rows = np.arange(batch)
    rows.flags.writeable = False
    return rows


def numpy_to_device(array: np.ndarray, device: th.device | str) -> th.Tensor:
    """
    A tensor on ``device`` of a fresh numpy array that nothing else writes to: on CPU it shares the array's memory
    (``th.from_numpy``, ~1 us, where ``th.as_tensor`` and SB3's ``obs_as_tensor`` take several), elsewhere a copy.
    """
    tensor = th.from_numpy(array)
    # a no-op ``to`` still dispatches: a third of the call, several times a rollout step
    on_cpu = (device.type if isinstance(device, th.device) else th.device(device).type) == "cpu"
    return tensor if on_cpu else tensor.to(device)


def gather_options(values: th.Tensor, options: th.Tensor) -> th.Tensor:
    """
    Pick, for each row ``i`` of a batch, the entry of its own option ``options[i]``.

    :param values: Tensor of shape (batch, num_options) or (batch, num_options, dim)
    :param options: Integer tensor of shape (batch,)
    :return: Tensor of shape (batch,) or (batch, dim)
    """
    if not values.requires_grad and not (th.jit.is_tracing() or th.compiler.is_compiling()):
        # rollout steps: one indexing op (the same entries) where gather takes five; with gradients gather stays, its
        # backward a scatter-add where indexing's is an accumulating index_put (and when traced or exported, where
        # the cached row indices would fix the batch size)
        return values[row_indices(values.shape[0], values.device), options.long()]
    index = options.long().view(-1, 1)
    if values.dim() == 3:
        return values.gather(1, index.unsqueeze(-1).expand(-1, 1, values.shape[-1])).squeeze(1)
    return values.gather(1, index).squeeze(1)


def random_options(num_options: int, size: int) -> np.ndarray:
    """
    ``np.random.randint(num_options, size=size)``: the same draws from numpy's global generator, leaving it in the same
    state, several times faster where ``num_options`` is a power of two (one call of a rollout step).

    The legacy generator draws an integer below a power of two as one raw 32-bit output masked to its bits (a range
    of another size rejects draws above it, so it goes through ``randint``); ``tests/test_option_critic.py`` checks
    the two against each other.

    :param num_options: Number of options (the exclusive upper bound)
    :param size: Number of draws
    :return: int64 array of shape (size,)
    """
    bit_generator = getattr(np.random.mtrand._rand, "_bit_generator", None)
    if num_options > 1 and num_options & (num_options - 1) == 0 and bit_generator is not None:
        return (bit_generator.random_raw(size) & (num_options - 1)).view(np.int64)
    return np.random.randint(num_options, size=size)
