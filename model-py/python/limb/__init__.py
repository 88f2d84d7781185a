"""limb from Python: the mechanics of the human swing leg, with NumPy arrays.

Models (a shipped model, a model file, a population of the paper's Table 1, or an
individual from a body-segment table), their normal modes, simulations, gait numbers,
fits of the initial state, minimum-effort control, and passive walkers. The work is done
by limb's Rust library, with the same calls as the ``limb`` command line, so the numbers
equal the CLI's JSON to the last bit.

Units are SI throughout (m, kg, s, rad, rad/s, N m, J), except the cadence, in steps
per minute. Keyword arguments have the CLI's flag names (``--t-end`` is ``t_end``) and
defaults. Long calls release the GIL, so threads run them in parallel, and models
pickle, so process pools and Dask can ship them to workers.

Examples
--------
>>> import limb
>>> leg = limb.Model("paper-leg")
>>> tr = leg.simulate(theta=[0.4363, 0.4363], omega=[0.1, 0.1], t_end=2.0)
>>> tr.theta.shape
(201, 2)
"""

from __future__ import annotations

import importlib
import json as _json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _limb
from ._errors import InvalidArgument, LimbError, ModelFileError

__all__ = [
    "Control",
    "Diff",
    "Fit",
    "Gait",
    "InvalidArgument",
    "Joint",
    "LimbError",
    "Model",
    "ModelFileError",
    "Modes",
    "Segment",
    "State",
    "Sweep",
    "Trajectory",
    "WalkGait",
    "walk",
    "walk_sweep",
]

FloatArray = npt.NDArray[np.float64]
ArrayLike = Union[Sequence[float], FloatArray]

#: Collocation intervals per stride of :meth:`Model.control` (the CLI's ``--nodes``).
DEFAULT_NODES = 40


def _float(name: str, value: Any) -> float:
    """``value`` as a float, or :class:`InvalidArgument` naming ``name``."""
    if isinstance(value, bool):
        raise InvalidArgument(f"{name}: expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{name}: expected a number, got {value!r}") from None


def _int(name: str, value: Any, low: int, high: Optional[int] = None) -> int:
    """``value`` as an int in [low, high], or :class:`InvalidArgument`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgument(f"{name}: expected an integer, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        top = "" if high is None else f", {high}"
        raise InvalidArgument(f"{name} = {v} is out of range: it must be in [{low}{top}]")
    return v


def _vector(name: str, value: Optional[ArrayLike]) -> Optional[List[float]]:
    """A 1-D sequence of floats as a list (one per segment), or None."""
    if value is None:
        return None
    if type(value) is list and all(type(x) is float for x in value):
        return value  # already what the core takes: no copy through NumPy
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidArgument(
            f"{name}: expected a 1-D sequence of floats (one per segment), got {value!r}"
        ) from None
    if a.ndim != 1:
        raise InvalidArgument(
            f"{name}: expected a 1-D sequence of floats (one per segment), got an array of shape {a.shape}"
        )
    out: List[float] = a.tolist()
    return out


def _choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise InvalidArgument(
            f"{name}: unknown value {value!r}; allowed: {', '.join(allowed)}"
        )
    return value


def _assemble(cls: Any, fields: Dict[str, Any]) -> Any:
    """An instance of the frozen dataclass ``cls`` from all of its fields, without its
    generated ``__init__`` (one ``object.__setattr__`` per field): what keeps a short
    call's cost at the boundary small. ``fields`` must name every field."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


_METHODS = ("rk4", "dopri5", "dop853", "gauss", "gauss3")
_KNEES = ("ignore", "stop", "lock")


@dataclass(frozen=True)
class Segment:
    """One segment of a chain, proximal first.

    Attributes
    ----------
    name : str
        The segment's name (``thigh``, ``shank``, ...).
    length : float
        Length L (m), joint to joint.
    mass : float
        Mass m (kg).
    com : float
        Distance C of the centre of mass from the proximal joint (m).
    inertia : float
        Moment of inertia about the proximal joint (kg m^2).
    """

    name: str
    length: float
    mass: float
    com: float
    inertia: float


@dataclass(frozen=True)
class Joint:
    """A joint with elements, at the proximal end of a segment of a model file.

    Attributes
    ----------
    name : str
        The joint's name (``hip``, ``knee``, ...).
    torque : bool
        Whether it has a torque input.
    damping : float or None
        Viscous damping (N m s/rad).
    stiffness : float or None
        Rotational stiffness (N m/rad).
    rest : float or None
        Rest angle of the spring (rad).
    """

    name: str
    torque: bool
    damping: Optional[float]
    stiffness: Optional[float]
    rest: Optional[float]


@dataclass(frozen=True)
class Modes:
    """The exact normal modes of the linearised chain (the paper, Eq. 33-34), slow first.

    Attributes
    ----------
    omega : ndarray, shape (N,)
        Angular frequencies (rad/s).
    period : ndarray, shape (N,)
        Periods 2 pi/omega (s).
    shape : ndarray, shape (N, N)
        Row k is mode k's amplitudes of theta_1..theta_N, scaled so that segment 1 is 1
        (or, for a mode that does not move segment 1, its largest component).
    """

    omega: FloatArray
    period: FloatArray
    shape: FloatArray


@dataclass(frozen=True)
class State:
    """A state of the chain: angles from the downward vertical and their rates.

    Attributes
    ----------
    theta : ndarray, shape (N,)
        Angles theta_1..theta_N (rad).
    omega : ndarray, shape (N,)
        Angular velocities (rad/s).
    """

    theta: FloatArray
    omega: FloatArray


@dataclass(frozen=True)
class Trajectory:
    """A run of the model, sampled from the integrator's dense output.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s).
    theta : ndarray, shape (n, N)
        Angles (rad), column i for segment i + 1.
    omega : ndarray, shape (n, N)
        Angular velocities (rad/s).
    energy : ndarray, shape (n,)
        Energy H = K + V (J).
    torque : ndarray, shape (n, J), or None
        With joint elements: each joint's total torque (N m).
    work : ndarray, shape (n, J), or None
        With joint elements: each joint's work so far (J).
    joints : list of str
        The joints of ``torque`` and ``work``.
    columns : list of str
        The CLI's CSV column names, in the order of :meth:`to_pandas`.
    final_state : State
        The state at the end of the run (also when ``sample`` was None).
    summary : dict
        The run's method, knee policy, end time, energy drift, step counts, and
        ``rust_wall_s``, the wall time of the run inside the library (s).
    """

    t: FloatArray
    theta: FloatArray
    omega: FloatArray
    energy: FloatArray
    torque: Optional[FloatArray]
    work: Optional[FloatArray]
    joints: List[str]
    columns: List[str]
    final_state: State
    summary: Dict[str, Any]

    def to_pandas(self) -> Any:
        """The samples as a pandas DataFrame with the CLI's CSV column names.

        Returns
        -------
        pandas.DataFrame
            Columns ``t_s``, ``theta1_rad``.., ``omega1_rad_s``.., ``energy_j`` and,
            with joint elements, ``<joint>_torque_nm``.., ``<joint>_work_j``...

        Raises
        ------
        ImportError
            When pandas is not installed.
        """
        # Imported by name: pandas is optional and ships no type information.
        pd = importlib.import_module("pandas")
        parts = [self.t[:, None], self.theta, self.omega, self.energy[:, None]]
        if self.torque is not None and self.work is not None:
            parts += [self.torque, self.work]
        return pd.DataFrame(np.hstack(parts), columns=self.columns)


@dataclass(frozen=True)
class Gait:
    """Gait numbers of a run (the paper, Section 6; ``limb gait``).

    Attributes
    ----------
    half_period : float
        T1/2 (s).
    theta1_max : float
        The thigh's amplitude (rad).
    cadence : float
        Steps per minute.
    step_length : float
        Step length (m).
    speed : float
        Speed (m/s).
    swings : int
        Complete swings averaged.
    turning_points : ndarray
        Times of the thigh's turning points (s).
    zero_crossings : ndarray
        Times of theta1's zero crossings (s).
    json : dict
        The CLI's JSON (``limb gait --json``), keys as there.
    """

    half_period: float
    theta1_max: float
    cadence: float
    step_length: float
    speed: float
    swings: int
    turning_points: FloatArray
    zero_crossings: FloatArray
    json: Dict[str, Any] = field(repr=False)

    @staticmethod
    def _of(d: Dict[str, Any]) -> "Gait":
        return Gait(
            half_period=d["half_period_s"],
            theta1_max=d["theta1_max_rad"],
            cadence=d["cadence_steps_per_min"],
            step_length=d["step_length_m"],
            speed=d["speed_m_s"],
            swings=d["swings"],
            turning_points=np.asarray(d["turning_points_s"], dtype=np.float64),
            zero_crossings=np.asarray(d["zero_crossings_s"], dtype=np.float64),
            json=d,
        )


def _state(d: Mapping[str, float]) -> State:
    """The state of the CLI's JSON keys ``theta1_rad``.. and ``omega1_rad_s``.. of an
    N-segment chain."""
    n = sum(1 for k in d if k.startswith("theta"))
    return State(
        theta=np.array([d[f"theta{i}_rad"] for i in range(1, n + 1)]),
        omega=np.array([d[f"omega{i}_rad_s"] for i in range(1, n + 1)]),
    )


def _joint_ranges(
    name: str, value: Optional[Mapping[str, Tuple[float, float]]]
) -> List[Tuple[str, float, float]]:
    """A mapping of names to (low, high) (rad, or rad/s for a rate's bound) as the
    core's list of (name, low, high), in the mapping's order."""
    if value is None:
        return []
    if not isinstance(value, Mapping):
        raise InvalidArgument(
            f"{name}: expected a dict of names to (low, high), got {value!r}"
        )
    out = []
    for k, v in value.items():
        try:
            low, high = v
        except (TypeError, ValueError):
            raise InvalidArgument(
                f"{name}[{k!r}]: expected a pair (low, high), got {v!r}"
            ) from None
        out.append((str(k), _float(f"{name}[{k!r}]", low), _float(f"{name}[{k!r}]", high)))
    return out


def _names(name: str, value: Union[str, Sequence[str]]) -> List[str]:
    """Joint names: a sequence of str, or one str of comma-separated names (``"all"``
    too)."""
    if isinstance(value, str):
        return [a.strip() for a in value.split(",")]
    try:
        items = list(value)
    except TypeError:
        raise InvalidArgument(f"{name}: expected joint names, got {value!r}") from None
    for a in items:
        if not isinstance(a, str):
            raise InvalidArgument(f"{name}: expected joint names (str), got {a!r}")
    return items


def _optional_float(name: str, value: Any) -> Optional[float]:
    return None if value is None else _float(name, value)


def _optional_str(name: str, value: Any) -> Optional[str]:
    if value is not None and not isinstance(value, str):
        raise InvalidArgument(f"{name}: expected a joint's name (str), got {value!r}")
    return value


@dataclass(frozen=True)
class Fit:
    """The initial state that makes a target gait (``limb fit``).

    Attributes
    ----------
    status : str
        ``"reached"`` or ``"unreachable"`` (the CLI's exit 0 or 3); not an exception.
    initial_state : State
        The fitted (or closest) initial state: N angles (rad) and N rates (rad/s).
    gait : Gait
        The gait numbers it produces.
    json : dict
        The CLI's JSON (``limb fit --json``), keys as there (without ``meta``):
        ``segments`` gives the state by the model's segment and joint names,
        ``joint_rows`` the ranges kept on joint angles, ``leg_length_m`` and
        ``step_point`` the leg of a step; ``report`` is added, the gait's numbers.
    """

    status: str
    initial_state: State
    gait: Gait
    json: Dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Control:
    """The minimum-effort periodic swing (``limb control``).

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"infeasible"`` or ``"failed"``, as the CLI's JSON; not an
        exception.
    effort : float
        J = int sum_j tau_j^2 dt over the stride, summed over the actuated joints
        (N^2 m^2 s).
    period : float
        The stride's period (s).
    t : ndarray, shape (n,)
        Collocation times (s).
    theta : ndarray, shape (n, N)
        Angles of the N segments (rad).
    omega : ndarray, shape (n, N)
        Angular velocities (rad/s).
    torque : dict of str to ndarray
        Each joint's torque by the model's joint name (N m; zero at a joint without
        input), as the CLI's ``samples.torque_nm``; a two-segment chain also has
        ``"hip"`` and ``"knee"`` (its first and second joint).
    initial_state : State
        x(0): N angles (rad) and N rates (rad/s).
    reason : str or None
        Why a solve is not optimal.
    json : dict
        The CLI's JSON scalars (``limb control --json``, without ``samples`` and
        ``meta``), keys as there: ``joints`` gives every joint's effort, peak, RMS and
        work by name, ``joint_ranges`` the ranges imposed.
    """

    status: str
    effort: float
    period: float
    t: FloatArray
    theta: FloatArray
    omega: FloatArray
    torque: Dict[str, FloatArray]
    initial_state: State
    reason: Optional[str]
    json: Dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Diff:
    """A model against its pinned equations (``limb check``).

    Attributes
    ----------
    unchanged : bool
        True when every equation and value is as pinned.
    changes : dict
        ``parameters_changed``, ``parameters_added``, ``parameters_removed``,
        ``equations_changed``, ``equations_added``, ``equations_removed``, ``renamed``.
    summary : str
        One line (empty when unchanged).
    text : str
        The CLI's readable diff (empty when unchanged).
    """

    unchanged: bool
    changes: Dict[str, Any]
    summary: str
    text: str


@dataclass(frozen=True)
class WalkGait:
    """A period-one gait of a passive walker (``limb walk``).

    Attributes
    ----------
    kind : str
        ``period-one``, or ``long`` / ``short`` when there are two.
    state_after_strike : dict of str to float
        The state just after heel strike (rad, rad/s).
    step_period : float
        Step period (s, or sqrt(L/g) for a dimensionless walker).
    step_length : float
        Step length (m, or L).
    speed : float
        Speed.
    eigenvalues : ndarray of complex
        Eigenvalues of the linearised stride map.
    stable : bool
        Every eigenvalue inside the unit circle.
    json : dict
        The CLI's JSON of this gait.
    """

    kind: str
    state_after_strike: Dict[str, float]
    step_period: float
    step_length: float
    speed: float
    eigenvalues: npt.NDArray[np.complex128]
    stable: bool
    json: Dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Sweep:
    """A passive walker over a range of slopes (``limb walk --sweep``).

    Attributes
    ----------
    slope : ndarray, shape (n,)
        The slopes (rad).
    period : list of int or None
        The attractor's least period at each slope (None: aperiodic or fallen).
    fell : ndarray of bool
        Whether the walker fell at each slope.
    first_period_doubling_slope : float or None
        The first slope where the period doubles (rad).
    falling_slope : float or None
        The first slope where the walker falls (rad).
    json : dict
        The CLI's JSON, keys as there.
    """

    slope: FloatArray
    period: List[Optional[int]]
    fell: npt.NDArray[np.bool_]
    first_period_doubling_slope: Optional[float]
    falling_slope: Optional[float]
    json: Dict[str, Any] = field(repr=False)


def _rebuild(state: Tuple[Any, ...]) -> "Model":
    """Unpickles a :class:`Model` from :meth:`Model.__reduce__`'s state."""
    kind = state[0]
    if kind == "shipped":
        core = _limb.Core.load(state[1])
    elif kind == "file":
        core = _limb.Core.from_text(state[2], state[1])
    elif kind == "population":
        core = _limb.Core.population(state[1], state[2])
    elif kind == "individual":
        core = _limb.Core.individual(*state[1:])
    else:
        raise LimbError(f"cannot unpickle a model of kind {kind!r}")
    return Model._wrap(core)


class Model:
    """A limb model: a chain of segments, ready to run.

    Parameters
    ----------
    name : str
        A shipped model (``paper-leg``, ``leg-with-foot``, ``arm``,
        ``paper-leg-knee-damper``), or a model file's path (ending in ``.toml`` or
        holding a path separator), as the CLI's ``--model`` takes it.

    Raises
    ------
    ModelFileError
        An unknown name, or a model file that cannot be read or is wrong.

    Notes
    -----
    A model is immutable; threads may share it. It pickles: a model file travels as its
    text (so a worker needs no copy of the file), a shipped model by its name, a
    population by its name and inertia convention, an individual by its height, mass,
    sex and tables.
    """

    __slots__ = ("_core", "_info")

    def __init__(self, name: str) -> None:
        if not isinstance(name, str):
            raise InvalidArgument(f"name: expected a model's name or path, got {name!r}")
        self._core = _limb.Core.load(name)
        self._info = self._core.describe()

    @classmethod
    def _wrap(cls, core: Any) -> "Model":
        m = cls.__new__(cls)
        m._core = core
        m._info = core.describe()
        return m

    @classmethod
    def from_file(cls, path: Union[str, "os.PathLike[str]"]) -> "Model":
        """A model file (TOML, the grammar of ``limb_model!``).

        Parameters
        ----------
        path : str or path-like
            The file.

        Returns
        -------
        Model

        Raises
        ------
        ModelFileError
            The file cannot be read, or is wrong: ``.line``, ``.column`` and ``.key``
            locate the first mistake.
        """
        p = os.fspath(path)
        try:
            with open(p, encoding="utf-8") as f:
                text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            raise ModelFileError(f"{p}: cannot read the model file: {e}", path=p) from None
        return cls._wrap(_limb.Core.from_text(text, p))

    @classmethod
    def population(cls, name: str = "bulgarian", inertia: str = "paper") -> "Model":
        """The paper's two-segment leg of a population of Table 1.

        Parameters
        ----------
        name : str, default "bulgarian"
            ``bulgarian``, ``russian``, ``german`` or ``us-american``.
        inertia : str, default "paper"
            ``paper`` (Eq. 32: (Ixx + Iyy - Izz)/2 + m C^2) or ``rigid``.

        Returns
        -------
        Model
        """
        return cls._wrap(_limb.Core.population(str(name), str(inertia)))

    @classmethod
    def individual(
        cls,
        height: float,
        mass: float,
        sex: str,
        bsp: str = "de-leva",
        inertia: str = "paper",
    ) -> "Model":
        """The paper's leg of one person, from a body-segment table.

        Parameters
        ----------
        height : float
            Body height (m).
        mass : float
            Body mass (kg).
        sex : str
            ``male`` or ``female``.
        bsp : str, default "de-leva"
            ``de-leva`` (de Leva 1996) or ``winter`` (Winter 2009; with
            ``inertia="rigid"`` only).
        inertia : str, default "paper"
            ``paper`` or ``rigid``.

        Returns
        -------
        Model

        Raises
        ------
        InvalidArgument
            A height or mass outside the table's range, named with the range.
        """
        return cls._wrap(
            _limb.Core.individual(
                _float("height", height), _float("mass", mass), str(sex), str(bsp), str(inertia)
            )
        )

    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        return (_rebuild, (self._core.state(),))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Model):
            return NotImplemented
        same: bool = self._core.state() == other._core.state()
        return same

    def __hash__(self) -> int:
        return hash(self._core.state())

    def __repr__(self) -> str:
        return f"Model({self.name!r}, {self._info['origin']!r})"

    @property
    def name(self) -> str:
        """The model's name: the file's ``name``, the population's, or ``individual``."""
        name: str = self._info["label"]
        return name

    @property
    def gravity(self) -> float:
        """Gravitational acceleration g (m/s^2)."""
        g: float = self._info["gravity"]
        return g

    @property
    def inertia(self) -> str:
        """The inertia convention (``paper``, ``rigid``, or ``as in the model file``)."""
        i: str = self._info["inertia"]
        return i

    @property
    def segments(self) -> List[Segment]:
        """The segments, proximal first (inertia about the proximal joint)."""
        return [Segment(**s) for s in self._info["segments"]]

    @property
    def joints(self) -> List[Joint]:
        """The joints with elements, proximal first (empty for the paper's leg)."""
        return [Joint(**j) for j in self._info["joints"]]

    def modes(self) -> Modes:
        """The exact normal modes, slow first (``limb modes``).

        Returns
        -------
        Modes
            ``omega`` (N,) rad/s, ``period`` (N,) s, ``shape`` (N, N), row k mode k.
        """
        omega, period, shape = self._core.modes()
        return Modes(omega=omega, period=period, shape=shape)

    def simulate(
        self,
        theta: Optional[ArrayLike] = None,
        omega: Optional[ArrayLike] = None,
        t_end: float = 20.0,
        sample: Optional[float] = 0.01,
        method: str = "dop853",
        rtol: float = 1e-10,
        atol: float = 1e-10,
        step: Optional[float] = None,
        knee: Optional[str] = None,
    ) -> Trajectory:
        """Integrates the model from an initial state (``limb simulate``).

        Parameters
        ----------
        theta : array_like, shape (N,), optional
            Initial angles from the downward vertical (rad). Default: 9 deg each.
        omega : array_like, shape (N,), optional
            Initial angular velocities (rad/s). Default: 0.1 rad/s each.
        t_end : float, default 20.0
            Duration (s).
        sample : float or None, default 0.01
            Sampling interval of the trajectory (s); None keeps no samples (the
            arrays are empty; ``final_state`` is still there).
        method : str, default "dop853"
            ``rk4``, ``dopri5``, ``dop853``, ``gauss`` or ``gauss3``.
        rtol, atol : float, default 1e-10
            Tolerances of the adaptive methods.
        step : float, optional
            Step of the fixed-step methods (s); default 0.001.
        knee : str, optional
            ``ignore`` (None, the paper's free double pendulum), ``stop`` or ``lock``.

        Returns
        -------
        Trajectory

        Raises
        ------
        InvalidArgument
            A wrong shape, a non-finite value, an unknown method, a non-positive time.
        """
        sample_s = None if sample is None else _float("sample", sample)
        step_s = None if step is None else _float("step", step)
        d = self._core.simulate(
            _vector("theta", theta),
            _vector("omega", omega),
            _float("t_end", t_end),
            sample_s,
            _choice("method", method, _METHODS),
            _float("rtol", rtol),
            _float("atol", atol),
            step_s,
            None if knee is None else _choice("knee", knee, _KNEES),
        )
        return _assemble(  # type: ignore[no-any-return]
            Trajectory,
            dict(
                t=d["t"],
                theta=d["theta"],
                omega=d["omega"],
                energy=d["energy"],
                torque=d.get("torque"),
                work=d.get("work"),
                joints=d["joints"],
                columns=d["columns"],
                final_state=_assemble(State, dict(theta=d["final_theta"], omega=d["final_omega"])),
                summary=d["summary"],
            ),
        )

    def gait(
        self,
        theta: Optional[ArrayLike] = None,
        omega: Optional[ArrayLike] = None,
        t_end: float = 20.0,
        method: str = "dop853",
        rtol: float = 1e-10,
        atol: float = 1e-10,
        step: Optional[float] = None,
        knee: Optional[str] = None,
        step_definition: str = "paper",
        half_period: str = "swings",
        swings: Optional[int] = None,
    ) -> Gait:
        """The gait numbers of a run (``limb gait``; the paper, Section 6).

        Parameters
        ----------
        theta, omega, t_end, method, rtol, atol, step, knee
            As :meth:`simulate`.
        step_definition : str, default "paper"
            ``paper`` ((L1 + L2) sin(2 theta1,max)), ``chord`` or ``ankle``.
        half_period : str, default "swings"
            ``swings`` or ``zero-crossings``.
        swings : int, optional
            Average only the first ``swings`` complete swings (>= 1).

        Returns
        -------
        Gait
        """
        n_swings = None if swings is None else _int("swings", swings, 1)
        d = self._core.gait(
            _vector("theta", theta),
            _vector("omega", omega),
            _float("t_end", t_end),
            _choice("method", method, _METHODS),
            _float("rtol", rtol),
            _float("atol", atol),
            None if step is None else _float("step", step),
            None if knee is None else _choice("knee", knee, _KNEES),
            _choice("step_definition", step_definition, ("paper", "chord", "ankle")),
            _choice("half_period", half_period, ("swings", "zero-crossings")),
            n_swings,
        )
        return Gait._of(d)

    def fit(
        self,
        step_length: Optional[float] = None,
        cadence: Optional[float] = None,
        theta: Optional[ArrayLike] = None,
        omega: Optional[ArrayLike] = None,
        bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
        free: Optional[Sequence[str]] = None,
        tol: float = 1e-6,
        swings: int = 4,
        starts: int = 8,
        knee: Optional[str] = None,
        step_definition: str = "paper",
        half_period: str = "swings",
        *,
        amplitude: Optional[float] = None,
        period: Optional[float] = None,
        step_point: Optional[str] = None,
        ranges: Optional[Mapping[str, Tuple[float, float]]] = None,
    ) -> Fit:
        """The initial state whose passive swing makes a target gait (``limb fit``).

        Any chain of 1 to 6 segments (docs/fit-chains.md): the unknowns are its N
        initial angles and N rates. The target is a step length and a cadence, or an
        amplitude and a period; the step is measured at the step point.

        Parameters
        ----------
        step_length : float, optional
            Target step length (m), at the step point; with ``cadence``.
        cadence : float, optional
            Target cadence (steps/min).
        theta, omega : array_like, shape (N,), optional
            The start (rad, rad/s), proximal first; default 15 deg and 10 deg on a
            two-segment chain, 15 deg each on another, and 0 rad/s each. Unknowns not
            in ``free`` stay at these values.
        bounds : dict of str to (float, float), optional
            Bounds over the paper's Table 2 defaults, by name: ``theta1``..``thetaN``
            (rad), ``omega1``..``omegaN`` (rad/s), ``knee`` (the flexion
            theta_(k-1) - theta_k of the joint named knee, or the second joint of a
            two-segment chain, rad). Defaults: theta1 in [-20, 30] deg, theta2 in
            [-90, 30] deg where the second joint is the knee, any other angle in
            [-90, 90] deg, every rate in [-5, 5] rad/s, knee in [0, 70] deg.
        free : sequence of str, optional
            The unknowns to fit, from ``theta1``..``thetaN``, ``omega1``..``omegaN``
            (default all 2N).
        tol : float, default 1e-6
            Relative residual of both targets to call the gait reached.
        swings : int, default 4
            Swings the gait numbers average.
        starts : int, default 8
            Starts of the multistart.
        knee : str, optional
            ``ignore`` (None), ``stop`` or ``lock``; a stop or lock needs two segments.
        step_definition, half_period : str
            As :meth:`gait`.
        amplitude : float, optional
            Target amplitude A of theta1 (rad), above 0 and below pi/4, with ``period``
            instead of ``step_length`` and ``cadence``: reached as the paper's step
            L_leg sin(2A), so ``step_definition`` must be ``paper``.
        period : float, optional
            Target period of the stride, two steps (s): the cadence 2 x 60 s / period.
        step_point : str, optional
            The joint that ends the leg of a step (L_leg is the summed length of the
            segments above it); default the model's ``step_point``, else the distal
            end. Not the first joint.
        ranges : dict of str to (float, float), optional
            Range of a joint's relative angle theta_j - theta_(j-1) at the start (rad),
            by the model's joint name (not the first), over the model file's ``range``
            and, on the knee, the default knee bound.

        Returns
        -------
        Fit
            ``status`` ``"reached"`` or ``"unreachable"``: an unreachable gait is a
            status, not an exception.

        Raises
        ------
        InvalidArgument
            A bad target or option, naming the argument and what it allows (an
            unknown joint lists the model's joints).
        """
        d = self._core.fit(
            _optional_float("step_length", step_length),
            _optional_float("cadence", cadence),
            _vector("theta", theta),
            _vector("omega", omega),
            _joint_ranges("bounds", bounds),
            None if free is None else _names("free", free),
            _float("tol", tol),
            _int("swings", swings, 0),
            _int("starts", starts, 0),
            None if knee is None else _choice("knee", knee, _KNEES),
            _choice("step_definition", step_definition, ("paper", "chord", "ankle")),
            _choice("half_period", half_period, ("swings", "zero-crossings")),
            _optional_float("amplitude", amplitude),
            _optional_float("period", period),
            _optional_str("step_point", step_point),
            _joint_ranges("ranges", ranges),
        )
        return Fit(
            status=d["status"],
            initial_state=_state(d["initial_state"]),
            gait=Gait._of(d["report"]),
            json=d,
        )

    def control(
        self,
        step_length: Optional[float] = None,
        cadence: Optional[float] = None,
        actuate: Union[str, Sequence[str]] = ("hip",),
        knee: Optional[str] = None,
        step_definition: str = "paper",
        nodes: int = DEFAULT_NODES,
        *,
        amplitude: Optional[float] = None,
        period: Optional[float] = None,
        step_point: Optional[str] = None,
        ranges: Optional[Mapping[str, Tuple[float, float]]] = None,
        starts: int = 2,
    ) -> Control:
        """The minimum-effort periodic swing for a target gait (``limb control``).

        Any chain of 1 to 6 segments (docs/control-chains.md): the torques at the
        actuated joints of least int sum_j tau_j^2 dt over one stride, by
        Hermite-Simpson collocation solved by sequential quadratic programming; the
        GIL is released meanwhile.

        Parameters
        ----------
        step_length : float, optional
            Target step length (m), at the step point; with ``cadence``.
        cadence : float, optional
            Target cadence (steps/min).
        actuate : str or sequence of str, default ("hip",)
            The joints with a torque, by the model's joint names (e.g. ``["hip",
            "knee", "ankle"]``, or ``"hip,knee"``), or ``"all"``; the others are
            passive. On a two-segment chain ``hip`` and ``knee`` name its first and
            second joint whatever their names.
        knee : str, optional
            The flexion theta_(k-1) - theta_k allowed at the joint named knee (the
            second of a two-segment chain): ``free`` (theta_k - theta_(k-1) in
            [-90, 90] deg) or ``no-hyperextension`` ([-90, 0] deg). Default (None):
            the model file's range of that joint if it declares one, else ``free``.
        step_definition : str, default "paper"
            ``paper`` (L_leg sin(2A)) or ``chord`` (2 L_leg sin(A)).
        nodes : int, default 40
            Collocation intervals per stride (even, 4 to 2000).
        amplitude : float, optional
            Target amplitude A of theta1 (rad), above 0 and below pi/2, with ``period``
            instead of ``step_length`` and ``cadence``: the step L_leg sin(2A) up to
            pi/4, 2 L_leg sin(A) above (so ``step_definition`` is not given with it).
        period : float, optional
            Target period of the stride, two steps (s).
        step_point : str, optional
            The joint that ends the leg of a step (L_leg is the summed length of the
            segments above it); default the model's ``step_point``, else the distal
            end. Not the first joint.
        ranges : dict of str to (float, float), optional
            Range of a joint's relative angle theta_j - theta_(j-1) over the stride
            (rad), any joint by name, actuated or not; over the model file's ``range``
            and ``knee``.
        starts : int, default 2
            Starts of the solver (1 to 10): the slow mode, then with the knee flexed by
            20 deg more each; the lowest optimal effort is kept.

        Returns
        -------
        Control
            ``status`` ``"optimal"``, ``"infeasible"`` or ``"failed"``: not an
            exception.

        Raises
        ------
        InvalidArgument
            A bad target or option, naming the argument and what it allows (an
            unknown joint in ``actuate`` lists the model's joints).
        """
        d = self._core.control(
            _optional_float("step_length", step_length),
            _optional_float("cadence", cadence),
            _names("actuate", actuate),
            None if knee is None else _choice("knee", knee, ("free", "no-hyperextension")),
            _choice("step_definition", step_definition, ("paper", "chord")),
            _int("nodes", nodes, 0),
            _optional_float("amplitude", amplitude),
            _optional_float("period", period),
            _optional_str("step_point", step_point),
            _joint_ranges("ranges", ranges),
            _int("starts", starts, 0),
        )
        t, theta, omega, torque = d.pop("t"), d.pop("theta"), d.pop("omega"), d.pop("torque")
        return Control(
            status=d["status"],
            effort=d["effort_n2m2s"],
            period=d["period_s"],
            t=t,
            theta=theta,
            omega=omega,
            torque=torque,
            initial_state=_state(d["initial_state"]),
            reason=d["reason"],
            json=d,
        )

    def pin(self) -> Dict[str, Any]:
        """The pinned equations and values (``limb equations --model FILE --format json``).

        Returns
        -------
        dict
            ``format``, ``model``, ``parameters`` and ``equations``, as the JSON.

        Raises
        ------
        InvalidArgument
            For a population or individual (the compiled leg has no model file).
        """
        pinned: Dict[str, Any] = _json.loads(self._core.pin())
        return pinned

    def check(self, pin: Union[Mapping[str, Any], str]) -> Diff:
        """This model against pinned equations (``limb check``).

        Parameters
        ----------
        pin : dict or str
            A pin from :meth:`pin`, or its JSON text (a file of ``limb equations
            --format json``).

        Returns
        -------
        Diff
        """
        text = pin if isinstance(pin, str) else _json.dumps(pin)
        d = self._core.check(text)
        return Diff(
            unchanged=d["unchanged"], changes=d["changes"], summary=d["summary"], text=d["text"]
        )


def walk(model: str, slope: float) -> List[WalkGait]:
    """The period-one gaits of a passive walker on a slope (``limb walk``).

    Parameters
    ----------
    model : str
        A shipped walker (``simplest``, ``compass``, ``kneed``, ``paper``) or a walker
        file's path.
    slope : float
        The slope (rad), 0 < slope < pi/2.

    Returns
    -------
    list of WalkGait
        Empty when the walker has no period-one gait there (the CLI's exit 3).
    """
    d = _limb.walk(str(model), _float("slope", slope))
    return [
        WalkGait(
            kind=g["kind"],
            state_after_strike=g["state_after_strike"],
            step_period=g["step_period"],
            step_length=g["step_length"],
            speed=g["speed"],
            eigenvalues=np.array([complex(e["re"], e["im"]) for e in g["eigenvalues"]]),
            stable=g["stable"],
            json=g,
        )
        for g in d["gaits"]
    ]


def walk_sweep(
    model: str, slope: Tuple[float, float], steps: int = 100, strides: int = 300
) -> Sweep:
    """A passive walker over evenly spaced slopes (``limb walk --sweep``).

    Parameters
    ----------
    model : str
        As :func:`walk`.
    slope : (float, float)
        From and to (rad), downhill, from < to.
    steps : int, default 100
        Slopes (at least 2).
    strides : int, default 300
        Strides per slope, half of them discarded as transient.

    Returns
    -------
    Sweep
    """
    try:
        lo, hi = slope
    except (TypeError, ValueError):
        raise InvalidArgument(f"slope: expected (from, to) in rad, got {slope!r}") from None
    d = _limb.walk_sweep(
        str(model), _float("slope", lo), _float("slope", hi), _int("steps", steps, 0),
        _int("strides", strides, 0),
    )
    points = d["slopes"]
    return Sweep(
        slope=np.array([p["slope_rad"] for p in points], dtype=np.float64),
        period=[p["period"] for p in points],
        fell=np.array([p["fell"] for p in points], dtype=bool),
        first_period_doubling_slope=d["first_period_doubling_slope_rad"],
        falling_slope=d["falling_slope_rad"],
        json=d,
    )

