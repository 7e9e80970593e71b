"""Class-K functions ``g(|D|)`` of the obstacle inequality (4.5), Sect. 4.4.3-4.4.4."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.exceptions import ModelError

#: ``g(|D|) / K`` for each kind (Sect. 4.4.3: G1-G4; Sect. 4.4.4: sigmoid).
SHAPES = {
    "quadratic": lambda D: D**2,
    "linear": lambda D: D,
    "tanh5": lambda D: np.tanh(5.0 * D),
    "tanh10": lambda D: np.tanh(10.0 * D),
    "sigmoid": lambda D: 1.0 / (1.0 + np.exp(-D)) - 0.5,
}


@dataclass(frozen=True)
class ClassK:
    """``g(|D|) = K * shape(|D|)``; ``K`` in m/s (for ``linear``: 1/s)."""

    kind: str
    gain: float

    def __post_init__(self) -> None:
        if self.kind not in SHAPES:
            raise ModelError(f"class-K kind '{self.kind}' unknown, expected one of {sorted(SHAPES)}")
        if not self.gain > 0:
            raise ModelError(f"class-K gain must be > 0, got {self.gain}")

    def __call__(self, D: np.ndarray) -> np.ndarray:
        """``g(|D|)``, elementwise."""
        return self.gain * SHAPES[self.kind](np.abs(D))

    def signed(self, D: np.ndarray) -> np.ndarray:
        """``sgn(D) g(|D|)``, the right-hand side term of (4.8).

        For ``linear`` that is ``K D``, and computed so: the same numbers from one product instead of
        four (a closed loop asks every tick), the sign of a zero apart (``sgn(-0) K |-0|`` is ``+0``;
        a distance less ``d`` is never ``-0``).
        """
        if self.linear_gain:
            return self.linear_gain * D
        return np.sign(D) * self(D)

    @property
    def linear_gain(self) -> float:
        """``K`` (1/s) where ``g`` is linear, so that :meth:`signed` is ``K D``; 0 otherwise."""
        return self.gain if self.kind == "linear" else 0.0
