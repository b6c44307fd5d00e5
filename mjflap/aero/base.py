"""The aerodynamic-model interface.

A model turns the wing's state into a wrench in the wing frame, moment about the wing base B.
Each model supplies one numba-compiled scalar kernel; the step loop calls it once per physics
step and the analysis calls the same kernel over a whole time series, so the rig's physics and
the analysis model cannot drift apart.

Kernel signature (all float64)::

    kernel(state, r, c, dr, rho, coeffs, out) -> None
      state  (13,) theta_r rad, dtheta_f rad/s, dtheta_r rad/s, ddtheta_f rad/s^2, ddtheta_r rad/s^2,
                   theta_f rad, t s (these two only matter to stateful models), then the body's
                   motion: u_x, u_y, u_z m/s, the velocity of the wing base B relative to the air,
                   and w_x, w_y, w_z rad/s, the angular velocity of the stroke-plane frame (the body
                   carrying the wing), both in the wing frame; all six are 0 on a rig bolted to the
                   ground. The wing's angular velocity is w + dtheta_f z_s + dtheta_r y_w.
      r, c, dr (N,) m, strip centres, chords and widths
      rho    kg/m^3
      coeffs (k,)  ``kernel_data(strips)``: the model's coefficients in the order of
                   ``coefficient_names``, then any per-strip constants the model needs
      out    (6,)  written: F_x, F_y, F_z (N) and M_x, M_y, M_z (N m, about B), wing frame

``state`` is version ``KERNEL_API`` of the layout ``STATE_FIELDS``. A version only appends fields
(version 2 appended the body's motion, for free flight), so a kernel that reads the fields it knows
keeps working; a model states the version it was written for (``kernel_api``) and is refused where
that version lacks what the flight needs (a version-1 kernel flies the fixed rigs, never a free body:
``FREE_FLIGHT_API``).

``kernel()`` is normally a ``numba.njit`` function. A plain Python function of the same signature
also flies, through the plain step loop, after a one-line notice (much slower: the README's
"Bring your own air" gives the measured factor).

A *stateful* model (``stateful = True``, the vortex lattice) keeps its whole state in the flat
float64 array it returns from ``kernel_data``; the kernel updates it in place at every call, in
time order. ``reset()`` returns it to rest (every flight starts from rest, so results are
deterministic), and ``failure()`` names a blow-up (the kernel then writes NaN).
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numba
import numba.experimental.function_type  # noqa: F401 (registers the numba type of first-class functions)
import numpy as np
from numba.core.dispatcher import Dispatcher
from numpy.typing import ArrayLike

from mjflap.errors import InputError, SimulationError, shown
from mjflap.geometry.wing import Strips


@dataclass(frozen=True)
class ModelOption:
    """One option of a model spec (``NAME:key=value``).

    Attributes:
        name: the key.
        kind: ``int``, ``float`` or ``str``.
        default: the value when the key is not given (what the factory's keyword defaults to).
        low, high: the closed range of a number (None: unbounded on that side).
        choices: the allowed values of a ``str`` option.
        unit: of a number, as printed (``mean chords``).
        doc: one line, what the option does.
    """
    name: str
    kind: type
    default: object
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    unit: str = ""
    doc: str = ""

    def allowed(self) -> str:
        """The allowed values, as an error line states them."""
        if self.kind is str:
            return "one of " + ", ".join(self.choices)
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return f"[{lo}, {hi}]" + (f" {self.unit}" if self.unit else "") + (" (an integer)" if self.kind is int else "")

    def parse(self, text: str, model: str) -> int | float | str:
        """The value of ``text`` for this option of ``model``; InputError (one line) if it is not allowed."""
        text = text.strip()
        said = f"{model} option {self.name} = {shown(text)}"
        if not text.isascii():     # int() and float() take other scripts' digits: the spec would not compare
            raise InputError(f"{said} must be written in ASCII digits and letters")
        if self.kind is str:
            if text not in self.choices:
                raise InputError(f"{said} must be {self.allowed()}")
            return text
        try:
            value = int(text) if self.kind is int else float(text)
        except ValueError:
            raise InputError(f"{said} is not {'an integer' if self.kind is int else 'a number'}; the allowed range "
                             f"is {self.allowed()}") from None
        if not math.isfinite(value) or (self.low is not None and value < self.low) or \
                (self.high is not None and value > self.high):
            raise InputError(f"{said} is outside the allowed range {self.allowed()}")
        return value

    def describe(self) -> dict:
        """JSON-plain: what ``mjflap models`` lists."""
        d = {"name": self.name, "type": self.kind.__name__, "default": self.default, "doc": self.doc}
        if self.kind is str:
            d["choices"] = list(self.choices)
        else:
            d.update(low=self.low, high=self.high, unit=self.unit)
        return d


@dataclass(frozen=True)
class WingWrench:
    """Aerodynamic wrench history.

    Attributes:
        force: (n, 3) N, wing frame.
        moment: (n, 3) N m, about the wing base B, wing frame.
    """
    force: np.ndarray
    moment: np.ndarray


STATE_FIELDS = ("theta_r", "dtheta_f", "dtheta_r", "ddtheta_f", "ddtheta_r", "theta_f", "t",
                "u_x", "u_y", "u_z", "w_x", "w_y", "w_z")
"""The kernel's ``state``, in order (units in the module docstring): version ``KERNEL_API``."""
KERNEL_API = 2
"""The version of the kernel contract (``STATE_FIELDS``, the signature) this mjflap calls kernels with."""
FREE_FLIGHT_API = 2
"""The first version whose state carries the body's motion: a model written for an older one cannot fly
on a free body (it would not see the body move)."""
BODY_MOTION = 7
"""Index in ``state`` of u_x, the first of the body-motion fields (u then w, 3 each)."""


class AeroModel(ABC):
    """An aerodynamic model of one rigid wing: subclass it, give ``name``, ``coefficients`` and
    ``kernel`` (module docstring), and register it (``mjflap.aero.register_model`` or an entry point)."""

    name: str = ""
    kernel_api: int = 1
    """The version of the kernel contract the model was written for: a model that states none was
    written for the first (it reads no body motion, so no free body may fly it)."""
    options: tuple = ()
    """The ``ModelOption`` s its spec takes (``NAME:key=value``), passed to its factory as keywords."""
    source: str = ""
    coefficient_names: tuple = ()
    stateful: bool = False
    """True when the kernel carries state from call to call (a wake): fly it in time order from rest."""

    def reset(self) -> None:  # noqa: B027 - deliberately a no-op default: a quasi-steady model keeps no state
        """Back to rest before a flight (nothing to do for a quasi-steady model)."""

    def failure(self) -> str | None:
        """None, or one line saying why the model's state blew up."""
        return None

    def wake(self) -> dict | None:
        """The wake the model's state holds now, for recordings (``lab.step_loop.wake_frame``): sheets "te"
        (and "le" where one is shed) of points (K+1, N+1, 3) m, inertial frame, row 0 on the edge, with
        their ring strengths "te_gamma", "le_gamma" (K, N) m^2/s; None for a model without a wake
        (the default)."""
        return None

    @abstractmethod
    def coefficients(self) -> np.ndarray:
        """(k,) the coefficient vector passed to the kernel."""

    @staticmethod
    @abstractmethod
    def kernel() -> Dispatcher:
        """The numba-compiled kernel (see module docstring)."""

    def kernel_data(self, strips: Strips) -> np.ndarray:
        """(k,) what the kernel receives as ``coeffs`` for these strips (default: the coefficients)."""
        return np.ascontiguousarray(self.coefficients(), dtype=float)

    def state_bytes(self, strips: Strips) -> float:
        """B, the memory this model's state needs for ``strips`` beyond the run's own (a wake; memory
        estimates add it before anything flies). Default: none."""
        return 0.0

    def describe(self) -> dict:
        """Name, source and named coefficients (what ``mjflap models`` lists)."""
        return {"name": self.name, "source": self.source, "notes": self.notes,
                "coefficients": dict(zip(self.coefficient_names, self.coefficients().tolist()))}

    notes: str = ""

    def wrench(self, strips: Strips, rho: float, theta_r: ArrayLike, dtheta_f: ArrayLike, dtheta_r: ArrayLike,
               ddtheta_f: ArrayLike | None = None, ddtheta_r: ArrayLike | None = None,
               theta_f: ArrayLike | None = None, t: ArrayLike | None = None, u: ArrayLike | None = None,
               w: ArrayLike | None = None) -> WingWrench:
        """Evaluate the kernel over a time series; every angle argument is (n,) in rad, rad/s, rad/s^2,
        ``t`` (n,) s; ``u`` (n, 3) or (3,) m/s and ``w`` (n, 3) or (3,) rad/s the body's motion in the
        wing frame (module docstring; default 0: a fixed rig). A stateful model needs ``theta_f`` and
        ``t`` and is flown from rest along the series (reset first); raises SimulationError if its state
        blows up."""
        theta_r = np.atleast_1d(np.asarray(theta_r, dtype=float))
        zeros = np.zeros_like(theta_r)
        if self.stateful and (theta_f is None or t is None):
            raise ValueError(f"the {self.name} model is stateful: it needs theta_f and t")

        def col(x):
            return zeros if x is None else np.broadcast_to(np.atleast_1d(np.asarray(x, float)), theta_r.shape)
        def vec(x):
            return np.zeros(theta_r.shape + (3,)) if x is None else \
                np.broadcast_to(np.asarray(x, float), theta_r.shape + (3,))
        state = np.ascontiguousarray(np.concatenate([np.stack([
            theta_r, col(dtheta_f), col(dtheta_r), col(ddtheta_f), col(ddtheta_r), col(theta_f), col(t)], axis=-1),
            vec(u), vec(w)], axis=-1))
        data = kernel_coeffs(self, strips)
        self.reset()
        out = np.empty((state.shape[0], 6))
        args = (self.kernel(), state, np.ascontiguousarray(strips.r, dtype=float),
                np.ascontiguousarray(strips.c, dtype=float), np.ascontiguousarray(strips.dr, dtype=float),
                float(rho), data, out)
        if is_compiled(args[0]):
            batch = compiled_for(_batch, args)

            def rows(a, b):
                batch(args[0], state[a:b], *args[2:7], out[a:b])
                return b - a
            in_chunks(state.shape[0], rows)
        else:
            plain_kernel_notice(self)
            for k in range(state.shape[0]):
                args[0](state[k], *args[2:7], out[k])
        msg = self.failure()
        if msg is not None:
            raise SimulationError(msg)
        return WingWrench(force=out[:, :3], moment=out[:, 3:])


_F64 = numba.types.float64[::1]
KERNEL_SIGNATURE = numba.types.void(_F64, _F64, _F64, _F64, numba.types.float64, _F64, _F64)
"""Every kernel's numba signature (see the module docstring): the loops that call a kernel take it
as a first-class function of this signature."""
KERNEL_TYPE = numba.types.FunctionType(KERNEL_SIGNATURE)


def is_compiled(kernel) -> bool:
    """Whether ``kernel`` is a numba-compiled function (the compiled loops need one)."""
    return isinstance(kernel, Dispatcher)


_NOTIFIED: set = set()


def plain_kernel_notice(model: AeroModel) -> None:
    """The one-line notice (once per model name and process) that ``model`` flies uncompiled."""
    if model.name not in _NOTIFIED:
        _NOTIFIED.add(model.name)
        import sys
        print(f"mjflap: note: aero model {model.name!r} has a plain Python kernel: it flies through the plain "
              f"step loop, much slower than a numba kernel", file=sys.stderr, flush=True)


def kernel_coeffs(model: AeroModel, strips) -> np.ndarray:
    """``model.kernel_data(strips)``, checked to be what the kernel signature takes: a 1-D,
    C-contiguous float64 array (never copied: a stateful model's kernel updates it in place)."""
    data = model.kernel_data(strips)
    if not (isinstance(data, np.ndarray) and data.dtype == np.float64 and data.ndim == 1
            and data.flags.c_contiguous):
        got = (f"a {data.ndim}-D {data.dtype} array{'' if data.flags.c_contiguous else ', not C-contiguous'}"
               if isinstance(data, np.ndarray) else f"a {type(data).__name__}")
        raise TypeError(f"aero model {model.name!r}: kernel_data() must return a 1-D C-contiguous float64 array, "
                        f"not {got}")
    return data


def compiled_for(dispatcher, args: tuple):
    """The machine code of ``dispatcher`` (a ``numba.njit(cache=True)`` function) for ``args``, with
    every numba-compiled argument typed as a first-class function rather than as that very function:
    a numba dispatcher argument must be an aero kernel (it is typed ``KERNEL_TYPE``, and must compile
    for ``KERNEL_SIGNATURE``), a ``numba.types.WrapperAddressProtocol`` gets its own ``signature()``.
    The code then holds no address of this process, so numba keeps it in its on-disk cache and a
    new process (a sweep worker, the next command) loads it instead of compiling it; a loop that
    takes a kernel as a plain argument would be compiled afresh in every process, for every kernel."""
    types = tuple(KERNEL_TYPE if isinstance(a, Dispatcher) else numba.typeof(a)
                  for a in args)
    return dispatcher.compile(types)


@numba.njit(cache=True)
def _batch(kernel, state, r, c, dr, rho, coeffs, out):
    for k in range(state.shape[0]):
        kernel(state[k], r, c, dr, rho, coeffs, out[k])


CHUNK_S = 0.2
"""s, about the longest one compiled call runs before control returns to Python, which then answers
a signal (Ctrl-C, SIGTERM) within about that long: a compiled loop cannot run Python's handlers."""


def in_chunks(total: int, run) -> int:
    """Run ``run(start, stop) -> units done`` over ``[0, total)`` in consecutive pieces whose sizes adapt
    so each takes about CHUNK_S / 2 to CHUNK_S (starting from one unit); returns the units done, stopping
    after the first piece that did fewer than asked. For a compiled loop whose state lives outside the
    call (MjData, a model's buffer), so the pieces are the whole loop bit for bit."""
    import time
    start, size = 0, 1
    while start < total:
        stop = min(total, start + size)
        t = time.perf_counter()
        done = run(start, stop)
        if done < stop - start:
            return start + done
        start, elapsed = stop, time.perf_counter() - t
        size = max(1, int(size * min(4.0, 0.5 * CHUNK_S / elapsed))) if elapsed > 0 else 4 * size
    return total
