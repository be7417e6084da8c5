"""A continuous LTI system as plain matrices with named signals (``Lti``), and its python-control twin.

The physics core builds its state spaces as numpy matrices; ``Lti.to_control()`` gives the
``control.StateSpace`` every analysis uses (bode, c2d, poles). The rig's nodes step the
matrices directly and never import python-control: it loads scipy.signal and matplotlib,
about 2 s of CPU per process, paid by every node of every rig start.
``Lti`` has the attributes the core reads from either form (``A``..``D``, ``nstates``,
``input_labels``, ``output_labels``, ``state_labels``), so code may take both.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Sequence

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import control

__all__ = ["Lti"]


class Lti(NamedTuple):
    """dx/dt = A x + B u, y = C x + D u (SI units, labels as python-control names them)."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    input_labels: Sequence[str]
    output_labels: Sequence[str]
    state_labels: Sequence[str]

    @property
    def nstates(self) -> int:
        return self.A.shape[0]

    def equilibrium(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The state at rest under constant inputs ``u`` (the first ``u.size`` inputs; 0 = A x + B u)."""
        u = np.asarray(u, float)
        return np.linalg.solve(np.asarray(self.A), -np.asarray(self.B)[:, :u.size] @ u)

    def to_control(self) -> "control.StateSpace":
        import control

        return control.ss(self.A, self.B, self.C, self.D, inputs=list(self.input_labels),
                          outputs=list(self.output_labels), states=list(self.state_labels))
