"""Network pieces of the deep baselines: seeded linear layers, the frozen initial-parameter
prior, target networks and their updates, and inverting gradients."""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn


def resolve_device(device: str | torch.device) -> torch.device:
    """``"auto"`` is CUDA when available, else the CPU."""
    if str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


def linear(
    n_in: int, n_out: int, init: str, generator: torch.Generator, std: float | None = None
) -> nn.Linear:
    """A linear layer initialised from ``generator`` (the global torch RNG is not touched).

    :param init: ``"kaiming"`` (weights N(0, 2/fan_in), bias 0), ``"normal"`` (weights
        N(0, std²), bias 0) or ``"default"`` (PyTorch's nn.Linear default, U(±1/√fan_in) for
        weights and bias).
    """
    layer = nn.utils.skip_init(nn.Linear, n_in, n_out)
    with torch.no_grad():
        if init == "kaiming":
            nn.init.kaiming_normal_(layer.weight, nonlinearity="relu", generator=generator)
            layer.bias.zero_()
        elif init == "normal":
            if std is None:
                raise ValueError("init='normal' needs std.")
            layer.weight.normal_(0.0, std, generator=generator)
            layer.bias.zero_()
        elif init == "default":
            bound = 1.0 / math.sqrt(n_in) if n_in > 0 else 0.0
            layer.weight.uniform_(-bound, bound, generator=generator)
            layer.bias.uniform_(-bound, bound, generator=generator)
        else:
            raise ValueError(f"Unknown init {init!r}.")
    return layer


def passthrough_layer(
    n_in: int,
    n_out: int,
    weights: Sequence[Sequence[float]] | None,
    bias: Sequence[float] | None,
) -> nn.Linear:
    """The frozen linear prior ``s ↦ W·s + b`` added to the parameter output (zero if not
    given). It gets no gradient, is never trained and is copied into the target network."""
    layer = nn.utils.skip_init(nn.Linear, n_in, n_out)
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()
        if weights is not None:
            w = torch.as_tensor(np.asarray(weights, np.float32))
            if tuple(w.shape) != (n_out, n_in):
                raise ValueError(
                    f"initial_parameter_weights must have shape (P, obs_dim) = ({n_out}, {n_in})"
                    f" in the agent's (scaled) units, got {tuple(w.shape)}."
                )
            layer.weight.copy_(w)
        if bias is not None:
            b = torch.as_tensor(np.asarray(bias, np.float32))
            if tuple(b.shape) != (n_out,):
                raise ValueError(
                    f"initial_parameter_bias must have P = {n_out} entries, got {tuple(b.shape)}."
                )
            layer.bias.copy_(b)
    layer.requires_grad_(False)
    return layer


def clone_module(module: nn.Module) -> nn.Module:
    """A target network: an exact, independent copy of ``module``."""
    target = copy.deepcopy(module)
    target.requires_grad_(False)
    return target


def soft_update(
    target: nn.Module | Sequence[torch.Tensor],
    source: nn.Module | Sequence[torch.Tensor],
    tau: float,
) -> None:
    """``θ' ← τ·θ + (1 − τ)·θ'`` for every trainable parameter (frozen ones are identical copies
    and are left as they are).

    :param target: the target network, or its trainable parameters from
        :func:`trainable_pairs` (faster: no module traversal).
    :param source: the online network, or its trainable parameters.
    """
    if isinstance(target, nn.Module) or isinstance(source, nn.Module):
        target, source = trainable_pairs(target, source)  # type: ignore[arg-type]
    target, source = list(target), list(source)
    if target:
        with torch.no_grad():
            torch._foreach_lerp_(target, source, tau)


def trainable_pairs(
    target: nn.Module, source: nn.Module
) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """The target's and the source's parameters that the source trains, in matching order."""
    pairs = [
        (t, s)
        for t, s in zip(target.parameters(), source.parameters(), strict=True)
        if s.requires_grad
    ]
    return [t for t, _ in pairs], [s for _, s in pairs]


def hard_update(target: nn.Module, source: nn.Module) -> None:
    """Make ``target`` an exact copy of ``source``."""
    target.load_state_dict(source.state_dict())


def invert_gradients(
    grad: torch.Tensor, values: torch.Tensor, low: float = -1.0, high: float = 1.0
) -> torch.Tensor:
    """Hausknecht & Stone's (2016) inverting-gradients rule for bounded outputs.

    For an ascent direction ``g`` on an output ``x`` bounded by ``[low, high]``, element-wise::

        ĝ = g · (high − x)/(high − low)   if g > 0
        ĝ = g · (x − low)/(high − low)    otherwise

    The step shrinks as ``x`` approaches the bound it is pushed towards, and changes sign once
    ``x`` is beyond it, which pushes ``x`` back inside.

    :param grad: ``∂J/∂x`` (the ascent direction).
    :param values: the outputs ``x`` (without exploration noise).
    :return: the modified gradient (a new tensor).
    """
    width = high - low
    return torch.where(grad > 0, grad * (high - values) / width, grad * (values - low) / width)
