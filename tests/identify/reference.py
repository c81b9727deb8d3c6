"""Plain-numpy reference implementations of the identifier equations (for tests only).

Written straight from the equations, in a stacked regressor form, so that the
compiled kernels are checked against an independent statement of 2.38/2.40, 2.69/2.73, 2.16.
"""

import numpy as np


def lms_reference(Y, U, n, n_beta, mu_a, mu_b, alpha0, beta0, output_error=False,
                  known=None, normalized=False, eps=0.0, start=0):
    """LMS (known=None) or IMLMS (known = fixed alpha) in explicit lag notation.

    ``normalized``: the steps of 2.73 (2.38) and 2.40 divided by ``eps + |phi|^2``, phi the
    stacked regressors of the r outputs (``sum_l sum_f w_l(k-f)^2 + r sum_ij u_j(k-i)^2``);
    ``start``: no update before sample ``start`` (the warm start)."""
    N, r = Y.shape
    m = U.shape[1]
    af = np.zeros(0) if known is None else np.asarray(known, float)
    nf = af.size
    p = n
    ns = nf + p
    ai = np.array(alpha0, float).copy()
    beta = np.array(beta0, float).copy()
    ystore = np.zeros((N + ns, r))  # ystore[ns + k] = stored output for sample k
    alphas, betas = [], []
    mub = np.broadcast_to(np.asarray(mu_b, float), (n_beta,))
    for k in range(N):
        def ylag(i, l, k=k):
            return ystore[ns + k - i, l]

        def ulag(i, j, k=k):
            return U[k - i, j] if k - i >= 0 else 0.0

        e = np.zeros(r)
        yp = np.zeros(r)
        wv = np.zeros((p, r))
        for l in range(r):
            for f in range(1, p + 1):
                wv[f - 1, l] = ylag(f, l) - sum(af[i - 1] * ylag(i + f, l)
                                                for i in range(1, nf + 1))
            yp[l] = (sum(af[i - 1] * ylag(i, l) for i in range(1, nf + 1))
                     + sum(ai[f] * wv[f, l] for f in range(p))
                     + sum(beta[i - 1, l, j] * ulag(i, j)
                           for i in range(1, n_beta + 1) for j in range(m)))
            e[l] = Y[k, l] - yp[l]
        if normalized:
            phi2 = (np.sum(wv ** 2) + r * sum(ulag(i, j) ** 2 for i in range(1, n_beta + 1)
                                               for j in range(m)))
            e = e / (eps + phi2)
        if k < start:
            e = np.zeros(r)
        ai = ai + 2 * np.asarray(mu_a) * np.array([np.sum(e * wv[f]) for f in range(p)])
        for i in range(1, n_beta + 1):
            for l in range(r):
                for j in range(m):
                    beta[i - 1, l, j] += 2 * mub[i - 1] * e[l] * ulag(i, j)
        ystore[ns + k] = yp if output_error else Y[k]
        alphas.append(ai.copy())
        betas.append(beta.copy())
    return np.array(alphas), np.array(betas)


def rls_reference(Y, U, n, p0, lam=1.0):
    """Sequential-output RLS (2.15/2.16) on stacked per-output regressors."""
    N, r = Y.shape
    m = U.shape[1]
    nt = n + n * r * m
    theta = np.zeros(nt)
    P = np.eye(nt) * p0
    out = []
    for k in range(N):
        P = P / lam
        for l in range(r):
            phi = np.zeros(nt)
            for i in range(1, n + 1):
                phi[i - 1] = Y[k - i, l] if k - i >= 0 else 0.0
            B = np.zeros((n, r, m))
            for i in range(1, n + 1):
                if k - i >= 0:
                    B[i - 1, l, :] = U[k - i]
            phi[n:] = B.ravel()
            e = Y[k, l] - phi @ theta
            Pphi = P @ phi
            den = 1.0 + phi @ Pphi
            theta = theta + Pphi * e / den
            P = P - np.outer(Pphi, Pphi) / den
        out.append(theta.copy())
    return np.array(out)
