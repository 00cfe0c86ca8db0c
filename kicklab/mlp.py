"""The policy's actor network and Gaussian in numpy, for sampling actions in the learner.

The pool asks the learner for actions about 750 times a second, one or two rows at a time.
A torch forward pass of the 2 x 64 actor costs ~50 us per call there, mostly torch's fixed
per-call work; the same arithmetic on numpy arrays costs a fraction of that, and every
microsecond the learner spends is taken from the two workers that share its two cores.
PPO's update itself stays in torch.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import torch

from kicklab.kickfile import actor_layer_keys


def relu(x: np.ndarray) -> np.ndarray:
    """max(x, 0), a module-level function so that a NumpyMLP pickles to pool workers."""
    return np.maximum(x, 0.0)


ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"tanh": np.tanh, "relu": relu}
LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


@dataclass(frozen=True)
class NumpyMLP:
    """A stack of linear layers with one activation between them (none after the last)."""

    #: per layer, the weight as (inputs, outputs): ``x @ w`` is torch's ``x @ weight.T``
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    activation: Callable[[np.ndarray], np.ndarray]

    @classmethod
    def actor(cls, tensors: Mapping[str, torch.Tensor], activation: str = "tanh") -> NumpyMLP:
        """The actor (obs -> action mean) of an SB3 MlpPolicy's tensors."""
        keys = actor_layer_keys(tensors)
        weights = tuple(_array(tensors[f"{k}.weight"]).T.copy() for k in keys)
        biases = tuple(_array(tensors[f"{k}.bias"]) for k in keys)
        return cls(weights, biases, ACTIVATIONS[activation])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The output rows for input rows ``x`` (float32)."""
        h = np.asarray(x, dtype=np.float32)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ w + b
            if i < last:
                h = self.activation(h)
        return h


def _array(tensor: torch.Tensor) -> np.ndarray:
    return tensor.detach().cpu().numpy().astype(np.float32)


def gaussian_log_prob(actions: np.ndarray, mean: np.ndarray, log_std: np.ndarray) -> np.ndarray:
    """Per row, the log-density of ``actions`` under independent normals (summed over the
    action's dimensions, as SB3's DiagGaussianDistribution), computed in float64."""
    z = (np.asarray(actions, np.float64) - mean) / np.exp(log_std)
    return (-0.5 * z * z - log_std - LOG_SQRT_2PI).sum(axis=-1)
