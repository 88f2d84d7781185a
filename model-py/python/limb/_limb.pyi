"""Stubs of the compiled module ``limb._limb`` (PyO3). The documented API is
:mod:`limb`; this module returns plain dicts and NumPy arrays to it."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt
from typing_extensions import final

# `_test_panic` joins the list when the module is built with the test-hooks feature.
__all__ = ["Core", "walk", "walk_sweep", "TEST_HOOKS"]

TEST_HOOKS: bool

@final
class Core:
    """A limb model, ready to run (immutable; threads share it)."""

    @staticmethod
    def load(model: str) -> Core: ...
    @staticmethod
    def from_text(text: str, origin: str) -> Core: ...
    @staticmethod
    def population(name: str, inertia: str) -> Core: ...
    @staticmethod
    def individual(height: float, mass: float, sex: str, bsp: str, inertia: str) -> Core: ...
    def state(self) -> Tuple[Any, ...]: ...
    def describe(self) -> Dict[str, Any]: ...
    def pin(self) -> str: ...
    def check(self, pinned: str) -> Dict[str, Any]: ...
    def modes(
        self,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def simulate(
        self,
        theta: Optional[List[float]],
        omega: Optional[List[float]],
        t_end: float,
        sample: Optional[float],
        method: str,
        rtol: float,
        atol: float,
        step: Optional[float],
        knee: Optional[str],
    ) -> Dict[str, Any]: ...
    def gait(
        self,
        theta: Optional[List[float]],
        omega: Optional[List[float]],
        t_end: float,
        method: str,
        rtol: float,
        atol: float,
        step: Optional[float],
        knee: Optional[str],
        step_definition: str,
        half_period: str,
        swings: Optional[int],
    ) -> Dict[str, Any]: ...
    def fit(
        self,
        step_length: Optional[float],
        cadence: Optional[float],
        theta: Optional[List[float]],
        omega: Optional[List[float]],
        bounds: List[Tuple[str, float, float]],
        free: Optional[List[str]],
        tol: float,
        swings: int,
        starts: int,
        knee: Optional[str],
        step_definition: str,
        half_period: str,
        amplitude: Optional[float],
        period: Optional[float],
        step_point: Optional[str],
        ranges: List[Tuple[str, float, float]],
    ) -> Dict[str, Any]: ...
    def control(
        self,
        step_length: Optional[float],
        cadence: Optional[float],
        actuate: List[str],
        knee: Optional[str],
        step_definition: str,
        nodes: int,
        amplitude: Optional[float],
        period: Optional[float],
        step_point: Optional[str],
        ranges: List[Tuple[str, float, float]],
        starts: int,
    ) -> Dict[str, Any]: ...

def walk(model: str, slope: float) -> Dict[str, Any]: ...
def walk_sweep(model: str, low: float, high: float, steps: int, strides: int) -> Dict[str, Any]: ...
