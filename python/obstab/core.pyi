from typing import Any, Union

import numpy as np
import numpy.typing as npt

class StateSpace:
    """x' = A x + B u, y = C x + D u (1/s)."""
    @property
    def A(self) -> npt.NDArray[np.float64]: ...
    @property
    def B(self) -> npt.NDArray[np.float64]: ...
    @property
    def C(self) -> npt.NDArray[np.float64]: ...
    @property
    def D(self) -> npt.NDArray[np.float64]: ...
    state_names: list[str]
    input_names: list[str]
    output_names: list[str]
    def frequency_response(self, w: npt.ArrayLike, input: int = 0, output: int = 0) -> npt.NDArray[np.complex128]:
        """G(j w), w in rad/s."""

def linspace(lo: float, hi: float, n: int) -> npt.NDArray[np.float64]: ...
def logspace(lo: float, hi: float, n: int) -> npt.NDArray[np.float64]:
    """n log-spaced frequencies lo..hi (rad/s)."""

Rational = tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]
def to_scipy(system: Union[StateSpace, Rational]) -> Any: ...
def to_control(system: Union[StateSpace, Rational]) -> Any: ...
