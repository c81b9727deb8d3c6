"""Sensor model of section VI-C: ``y = H x + bias + amplitude sin(omega t) + white noise``.

Each term is optional; the noise has its own random stream.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from equivsys._codegen import fixed_size, formula
from equivsys.sim import _arith
from equivsys.sim._arith import sensor_error
from equivsys.state import Reader, register

__all__ = ["Sensor", "SensorState", "sensor_read"]


class SensorState(NamedTuple):
    """The arrays of a :class:`Sensor` (its compiled state).

    Parameters
    ----------
    bias, amplitude, noise_std : ndarray, shape (r,)
        Constant bias, sinusoid amplitude and noise standard deviation.
    omega : ndarray, shape (1,)
        Frequency of the sinusoid, rad/s.
    err : ndarray, shape (r,)
        Scratch: the deterministic error of a sample.

    Examples
    --------
    >>> Sensor(1, bias=0.05).compiled_state.bias.tolist()
    [0.05]
    """

    bias: np.ndarray
    amplitude: np.ndarray
    noise_std: np.ndarray
    omega: np.ndarray
    err: np.ndarray




fixed_size(SensorState, "omega")
@formula
@nb.njit(cache=True, nogil=True, inline="always")
def sensor_read(ss, yp, t, has_noise, z, y):
    """``y = yp + bias + amplitude sin(omega t) (+ noise_std z)`` (:meth:`Sensor.measure`
    without faults)."""
    bias, amplitude, noise_std, omega, err = ss
    sensor_error(bias, amplitude, omega[0], t, err)
    for l in range(yp.shape[0]):
        y[l] = yp[l] + err[l]
    if has_noise:
        for l in range(yp.shape[0]):
            y[l] = y[l] + noise_std[l] * z[l]


@register("sensor")
class Sensor:
    """Adds sensor errors to the plant output.

    Parameters
    ----------
    r : int
        Number of outputs.
    bias : float or array_like of shape (r,)
        Constant bias s_b.
    amplitude : float or array_like of shape (r,)
        Amplitude s_a of a sinusoidal error.
    omega : float
        Frequency s_w of the sinusoidal error, rad/s.
    noise_std : float or array_like of shape (r,)
        Standard deviation of white measurement noise.
    rng : numpy.random.Generator, optional
        The sensor's own random stream (required when ``noise_std`` > 0).
    faults : sequence of mapping, optional
        Sensor faults, each ``{"kind", "t0", "t1", "value"}``: ``"dropout"`` (NaN readings for
        ``t0 <= t < t1``), ``"stuck"`` (the reading frozen at its value before ``t0``),
        ``"spike"`` (``value`` added for ``t0 <= t < t1``), ``"bias"`` (``value`` added from
        ``t0`` on).

    Examples
    --------
    >>> s = Sensor(1, bias=0.05)
    >>> s.measure([1.0], 0.0).tolist()
    [1.05]
    """

    def __init__(self, r: int, bias: ArrayLike = 0.0, amplitude: ArrayLike = 0.0,
                 omega: float = 0.0, noise_std: ArrayLike = 0.0,
                 rng: np.random.Generator | None = None,
                 faults: Sequence[dict[str, Any]] = ()) -> None:
        self.r = int(r)
        self.bias = np.broadcast_to(np.asarray(bias, float), (self.r,)).copy()
        self.amplitude = np.broadcast_to(np.asarray(amplitude, float), (self.r,)).copy()
        self.omega = float(omega)
        self.noise_std = np.broadcast_to(np.asarray(noise_std, float), (self.r,)).copy()
        for name, v in (("bias", self.bias), ("amplitude", self.amplitude),
                        ("noise_std", self.noise_std)):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name}: entries must be finite")
        if np.any(self.noise_std < 0):
            raise ValueError("noise_std: expected values >= 0")
        if np.any(self.noise_std > 0) and rng is None:
            raise ValueError("rng: a Generator is needed when noise_std > 0")
        self._rng = rng
        self._st = SensorState(self.bias, self.amplitude, self.noise_std,
                               np.array([self.omega]), np.zeros(self.r))
        self.faults = [dict(f) for f in faults]
        for i, f in enumerate(self.faults):
            if f.get("kind") not in ("dropout", "stuck", "spike", "bias"):
                raise ValueError(f"faults[{i}].kind: expected dropout, stuck, spike or bias, "
                                 f"got {f.get('kind')!r}")
        self._last = np.zeros(self.r)

    def error(self, t: float) -> np.ndarray:
        """Deterministic sensor error ``bias + amplitude sin(omega t)`` at time t.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        ndarray, shape (r,)
            The error (without the random part).
        """
        out = np.empty(self.r)
        _arith._sensor_error(self.bias, self.amplitude, self.omega, float(t), out)
        return out

    def measure(self, y_plant: ArrayLike, t: float) -> np.ndarray:
        """The sensor reading of the plant output at time t.

        Parameters
        ----------
        y_plant : array_like, shape (r,)
            Plant output ``H x(t)``.
        t : float
            Time, s.

        Returns
        -------
        ndarray, shape (r,)
            Measured output.
        """
        y = np.asarray(y_plant, dtype=float).reshape(self.r) + self.error(t)
        if np.any(self.noise_std > 0):
            y = y + self.noise_std * self._noise_rng().standard_normal(self.r)
        for f in self.faults:
            t0, t1 = f.get("t0", 0.0), f.get("t1", float("inf"))
            if f["kind"] == "bias" and t >= t0:
                y = y + f.get("value", 0.0)
            elif t0 <= t < t1:
                if f["kind"] == "dropout":
                    y = np.full(self.r, np.nan)
                elif f["kind"] == "stuck":
                    y = self._last.copy()
                elif f["kind"] == "spike":
                    y = y + f.get("value", 0.0)
        if not any(f["kind"] == "stuck" and f.get("t0", 0.0) <= t < f.get("t1", float("inf"))
                   for f in self.faults):
            self._last = y.copy()
        return y

    @property
    def compiled_state(self) -> SensorState:
        """The sensor's arrays (shared, not copies), for compiled code."""
        return self._st

    @property
    def rng(self) -> np.random.Generator | None:
        """The noise generator (None without noise)."""
        return self._rng

    def _noise_rng(self) -> np.random.Generator:
        """The generator of the noise (``__init__`` requires one when there is noise)."""
        if self._rng is None:
            raise ValueError("rng: a Generator is needed when noise_std > 0")
        return self._rng

    @property
    def has_noise(self) -> bool:
        """Whether white noise is added."""
        return bool(np.any(self.noise_std > 0))

    def has_stuck_fault(self) -> bool:
        """Whether a ``"stuck"`` fault is scheduled (it needs the previous reading)."""
        return any(f["kind"] == "stuck" for f in self.faults)

    def fault_active(self, t: float) -> bool:
        """Whether a fault changes the reading at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        bool
            True inside a fault's interval (a bias fault: from its ``t0`` on).
        """
        for f in self.faults:
            t0 = f.get("t0", 0.0)
            t1 = f.get("t1", float("inf"))
            if f["kind"] == "bias":
                if t >= t0:
                    return True
            elif t0 <= t < t1:
                return True
        return False

    def next_fault_sample(self, k0: int, k_limit: int, dt: float) -> int:
        """First sample ``k`` in ``[k0, k_limit)`` at which a fault is active.

        Parameters
        ----------
        k0 : int
            First sample to look at.
        k_limit : int
            End of the search.
        dt : float
            Sample period, s.

        Returns
        -------
        int
            The sample, or a very large number when none is.
        """
        if not self.faults:
            return 1 << 62
        best = 1 << 62
        import math

        for f in self.faults:
            t0 = f.get("t0", 0.0)
            k = max(k0, int(math.floor(t0 / dt)) - 1)
            while k < k_limit and not self.fault_active(k * dt):
                k += 1
            best = min(best, k)
        return best

    def noise_block(self, n: int) -> tuple[Any, np.ndarray]:
        """Draw the noise of the next ``n`` readings in advance (the compiled loop).

        Parameters
        ----------
        n : int
            Samples.

        Returns
        -------
        token : object
            For :meth:`consumed`.
        Z : ndarray, shape (n, r)
            Standard normal draws (zeros without noise).
        """
        if not self.has_noise or n == 0:
            return None, np.zeros((max(n, 1), self.r))
        rng = self._noise_rng()
        return rng.bit_generator.state, rng.standard_normal((n, self.r))

    def consumed(self, token: Any, used: int, last: ArrayLike | None = None) -> None:
        """Rewind the noise generator to just after ``used`` readings of a
        :meth:`noise_block`, and remember the last reading.

        Parameters
        ----------
        token : object
            From :meth:`noise_block`.
        used : int
            Readings used.
        last : array_like, shape (r,), optional
            The last reading (what a ``"stuck"`` fault would hold).
        """
        if token is not None:
            rng = self._noise_rng()
            rng.bit_generator.state = token
            if used:
                rng.standard_normal((used, self.r))
        if last is not None:
            self._last = np.array(last, dtype=float)

    # -- state files -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Configuration, faults, the last reading and the noise generator.

        Returns
        -------
        dict
            Plain data.
        """
        from equivsys.sim.plants import generator_state

        return {"r": self.r, "bias": self.bias.copy(), "amplitude": self.amplitude.copy(),
                "omega": self.omega, "noise_std": self.noise_std.copy(),
                "faults": [dict(f) for f in self.faults], "last": self._last.copy(),
                "rng": generator_state(self._rng)}

    @classmethod
    def from_state_dict(cls, d: dict[str, Any] | Reader) -> Sensor:
        """Rebuild from :meth:`state_dict` (every entry checked).

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        Sensor
            The sensor.
        """
        from equivsys.sim.plants import generator_from

        r = Reader(d, "sensor")
        n = r.int("r", 1, 10_000)
        faults = []
        for i, f in enumerate(r.list("faults", 10_000)):
            fr = Reader(f, f"sensor.faults[{i}]")
            out: dict[str, str | float] = {"kind": fr.str("kind", ("dropout", "stuck", "spike",
                                                                  "bias"))}
            for key in ("t0", "t1", "value"):
                if fr.has(key):
                    out[key] = fr.float(key, finite=key != "t1")
            faults.append(out)
        s = cls(n, r.array("bias", (n,)), r.array("amplitude", (n,)), r.float("omega"),
                r.array("noise_std", (n,)), generator_from(r.raw("rng"), "sensor.rng"), faults)
        s._last = r.array("last", (n,), finite=False)
        return s
