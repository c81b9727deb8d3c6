"""Sensor model of section VI-C: ``y = H x + bias + amplitude sin(omega t) + white noise``.

Each term is optional; the noise has its own random stream (spec 03 section 4.1).
"""

from __future__ import annotations

import numpy as np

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

    Examples
    --------
    >>> s = Sensor(1, bias=0.05)
    >>> s.measure([1.0], 0.0).tolist()
    [1.05]
    """

    def __init__(self, r: int, bias=0.0, amplitude=0.0, omega: float = 0.0, noise_std=0.0,
                 rng: np.random.Generator | None = None):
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
        return self.bias + self.amplitude * np.sin(self.omega * t)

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
        return y
