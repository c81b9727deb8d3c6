"""Sensor model of section VI-C: ``y = H x + bias + amplitude sin(omega t) + white noise``.

Each term is optional; the noise has its own random stream (spec 03 section 4.1).
"""

from __future__ import annotations

import numpy as np

from equivsys.sim import _arith

__all__ = ["Sensor"]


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

    def __init__(self, r: int, bias=0.0, amplitude=0.0, omega: float = 0.0, noise_std=0.0,
                 rng: np.random.Generator | None = None, faults=()):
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
        _arith.sensor_error(self.bias, self.amplitude, self.omega, float(t), out)
        return out

    def measure(self, y_plant, t: float) -> np.ndarray:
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
            y = y + self.noise_std * self._rng.standard_normal(self.r)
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
