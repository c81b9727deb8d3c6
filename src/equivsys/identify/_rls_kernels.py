"""Compiled RLS kernels (numba): exact start, then Bierman's U-D covariance update.

The recursion is that of eqs 2.15/2.16 on the stacked form of the MIMO model of eqs 2.25-2.28
(``theta = [alpha (n); beta.ravel()]``, the r scalar equations of a sample processed in
sequence, forgetting ``lambda`` applied once per sample), computed in two numerically sound
phases:

1. **Exact start** (``p0=None``). Until the record determines every parameter, the equations
   are rotated (Givens) into the triangular square-root information form ``R theta = z`` of
   the least-squares problem over the samples seen so far (``R'R = sum lambda^(k-j) phi
   phi'``), with no prior covariance at all. As soon as ``R`` is of full rank (every
   ``|R_ii| > RANK_TOL max |R_jj|``) the estimate is its least-squares solution, and ``P =
   R^-1 R^-T`` is stored as ``U diag(D) U'`` (``U = R^-1 diag(R^-1)^-1``, ``D = diag(R^-1)^2``),
   which needs no inverse of a normal matrix. With ``p0`` given the classic start
   ``P(0) = p0 I`` is used instead (``U = I``, ``D = p0``).
2. **Update** (eq 2.16) in Bierman's U-D factorized form: ``P`` stays symmetric positive
   definite by construction, so ``1 + phi'P phi >= 1`` (no division by zero) however badly the
   record is conditioned. Forgetting divides ``D`` by ``lambda``; it is suspended while the
   largest ``D`` exceeds a windup limit (a constant input with ``lambda < 1`` would otherwise
   grow P without bound).

Everything lives in one packed float64 buffer (:func:`rls_layout`), so that the streaming
``update()`` passes one array to a fixed-signature compiled step. Two code forms are generated
from the same statements, per size: loops (any size) and, for small sizes, straight-line code
with every coefficient, store entry and covariance factor in a local scalar (as the LMS kernels
of :mod:`equivsys.identify._kernels`). Both evaluate the same operations in the same order,
without fast-math, so they agree exactly (tests/identify/test_rls.py); ``run()`` and
``update()`` of one form are the same statements too.
"""

from __future__ import annotations

import functools
import inspect
from typing import Any

import numpy as np

from equivsys.identify._kernels import VEC_IN, _load_source

__all__ = ["rls_layout", "rls_kernels", "rls_ready", "straight_line", "RANK_TOL",
           "STEP_SIGNATURE"]

#: Bump when the generated code changes (part of the cache file name via the source digest).
GENERATOR_VERSION = 3
#: Relative size of the smallest diagonal entry of R at which the exact start is taken.
RANK_TOL = 1e-12
#: RLS with more parameters than this uses the loop form (straight-line code grows as nt^2).
MAX_STRAIGHT = 24
#: Fixed signature of the streaming step: (buf, y, u, out, count, output_error, warm_start)
#: (source text for a module that imports numba as ``nb``); ``y``, ``u`` any float64 vectors,
#: read only, as for the LMS step (:data:`equivsys.identify._kernels.VEC_IN`).
STEP_SIGNATURE = (f"nb.int64(nb.float64[::1], {VEC_IN}, {VEC_IN}, nb.float64[::1], nb.int64, "
                  "nb.boolean, nb.int64)")

_SCALARS = ("LAM", "ILAM", "SLAM", "PLIM", "PFAC", "INIT", "NEQ")


def rls_layout(n: int, nb_: int, m: int, r: int) -> dict:
    """Offsets of the packed RLS buffer: ``name -> (offset, shape)`` and ``"size"``.

    Order: ``theta (nt)``, ``U`` (strict upper triangle by columns, ``nt(nt-1)/2``), ``D
    (nt)``, ``R (nt, nt)``, ``z (nt)``, ``XS (n, r)``, ``US (nb, m)``, ``ysr (r)``,
    ``yst (r)``, ``us (m)``, then the scalars ``lam, 1/lam, sqrt(lam), windup limit, windup
    factor, initialized, equations absorbed``.
    """
    nt = n + nb_ * r * m
    parts = [("theta", (nt,)), ("U", (nt * (nt - 1) // 2,)), ("D", (nt,)), ("R", (nt, nt)),
             ("z", (nt,)), ("XS", (n, r)), ("US", (nb_, m)), ("ysr", (r,)), ("yst", (r,)),
             ("us", (m,))] + [(s.lower(), ()) for s in _SCALARS]
    out: dict[str, Any] = {}
    off = 0
    for name, shape in parts:
        out[name] = (off, shape)
        off += int(np.prod(shape))
    out["size"] = off
    out["nt"] = nt
    return out


# ---------------------------------------------------------------------------------------------
# The statements, as plain Python over the packed buffer. Upper-case names are the sizes and
# offsets, defined as literals in each generated module. These functions are copied verbatim
# into the generated source (inspect.getsource) and compiled there.
# ---------------------------------------------------------------------------------------------

# Sizes and offsets: placeholders here; each generated module defines them as literals.
NA = NB = NM = NR = NT = K0 = 0
O_TH = O_U = O_D = O_R = O_Z = O_XS = O_US = O_YSR = O_YST = O_USC = 0
O_LAM = O_ILAM = O_SLAM = O_PLIM = O_PFAC = O_INIT = O_NEQ = 0


def _absorb(buf, phi, yt):
    """Givens-rotate the equation ``phi' theta = yt`` into ``[R | z]`` (exact start)."""
    for i in range(NT):
        x = phi[i]
        if x == 0.0:
            continue
        rii = buf[O_R + i * NT + i]
        h = np.hypot(rii, x)
        c = rii / h
        s = x / h
        buf[O_R + i * NT + i] = h
        for j in range(i + 1, NT):
            t = buf[O_R + i * NT + j]
            w = phi[j]
            buf[O_R + i * NT + j] = c * t + s * w
            phi[j] = c * w - s * t
        t = buf[O_Z + i]
        buf[O_Z + i] = c * t + s * yt
        yt = c * yt - s * t


def _finish(buf):
    """Take the exact start when R is of full rank: theta = R^-1 z, P = U diag(D) U'."""
    dmax = 0.0
    dmin = np.inf
    for i in range(NT):
        d = abs(buf[O_R + i * NT + i])
        dmax = max(dmax, d)
        dmin = min(dmin, d)
    if not (dmax > 0.0 and dmin > RANK_TOL * dmax):
        return 0
    for i in range(NT - 1, -1, -1):
        acc = buf[O_Z + i]
        for j in range(i + 1, NT):
            acc -= buf[O_R + i * NT + j] * buf[O_TH + j]
        buf[O_TH + i] = acc / buf[O_R + i * NT + i]
    Ri = np.zeros((NT, NT))
    for c in range(NT):
        for i in range(c, -1, -1):
            acc = 1.0 if i == c else 0.0
            for j in range(i + 1, c + 1):
                acc -= buf[O_R + i * NT + j] * Ri[j, c]
            Ri[i, c] = acc / buf[O_R + i * NT + i]
    dm = 0.0
    for j in range(NT):
        buf[O_D + j] = Ri[j, j] * Ri[j, j]
        dm = max(dm, buf[O_D + j])
        o = j * (j - 1) // 2
        for i in range(j):
            buf[O_U + o + i] = Ri[i, j] / Ri[j, j]
    if buf[O_PFAC] > 0.0:
        buf[O_PLIM] = buf[O_PFAC] * dm
    buf[O_INIT] = 1.0
    return 1


def _init_sample(buf, phi, y):
    """The exact-start phase of one sample: forget, absorb the NR equations, try to start."""
    if buf[O_LAM] != 1.0:
        s = buf[O_SLAM]
        for a in range(NT * NT):
            buf[O_R + a] *= s
        for a in range(NT):
            buf[O_Z + a] *= s
    for l in range(NR):
        for a in range(NT):
            phi[a] = 0.0
        for i in range(NA):
            phi[i] = buf[O_XS + i * NR + l]
        for i in range(NB):
            for j in range(NM):
                phi[NA + (i * NR + l) * NM + j] = buf[O_US + i * NM + j]
        _absorb(buf, phi, y[l] / buf[O_YST + l])
    buf[O_NEQ] += NR
    if buf[O_NEQ] >= NT:
        return _finish(buf)
    return 0


def _sample_loops(buf, y, u, yp, phi, f, v, K, cnt, output_error, warm):
    """One sample in the loop form: predict, update (or absorb), shift the stores."""
    for l in range(NR):
        acc = 0.0
        for i in range(NA):
            acc += buf[O_TH + i] * buf[O_XS + i * NR + l]
        for i in range(NB):
            for j in range(NM):
                acc += buf[O_TH + NA + (i * NR + l) * NM + j] * buf[O_US + i * NM + j]
        yp[l] = acc
    used = 0
    if warm == 0 or cnt >= K0:
        used = 1
        if buf[O_INIT] != 0.0:
            if buf[O_LAM] != 1.0:
                dm = buf[O_D]
                for a in range(1, NT):
                    if buf[O_D + a] > dm:
                        dm = buf[O_D + a]
                if dm <= buf[O_PLIM]:
                    for a in range(NT):
                        buf[O_D + a] *= buf[O_ILAM]
            for l in range(NR):
                for a in range(NT):
                    phi[a] = 0.0
                for i in range(NA):
                    phi[i] = buf[O_XS + i * NR + l]
                for i in range(NB):
                    for j in range(NM):
                        phi[NA + (i * NR + l) * NM + j] = buf[O_US + i * NM + j]
                if l == 0:  # theta not yet changed in this sample: the prediction's error
                    e = y[l] / buf[O_YST + l] - yp[l]
                else:
                    e = y[l] / buf[O_YST + l]
                    for a in range(NT):
                        e -= phi[a] * buf[O_TH + a]
                for j in range(NT):  # f = U' phi, v = D f
                    acc = phi[j]
                    o = j * (j - 1) // 2
                    for i in range(j):
                        acc += buf[O_U + o + i] * phi[i]
                    f[j] = acc
                    v[j] = buf[O_D + j] * acc
                b = 1.0
                rbo = 1.0
                for j in range(NT):  # Bierman's update of U, D and the gain K
                    bo = b
                    b = bo + f[j] * v[j]
                    rb = 1.0 / b
                    buf[O_D + j] = buf[O_D + j] * (bo * rb)
                    lm = -f[j] * rbo
                    vj = v[j]
                    o = j * (j - 1) // 2
                    for i in range(j):
                        t = buf[O_U + o + i]
                        buf[O_U + o + i] = t + lm * K[i]
                        K[i] += vj * t
                    K[j] = vj
                    rbo = rb
                g = e * rbo
                for a in range(NT):
                    buf[O_TH + a] += K[a] * g
        else:
            _init_sample(buf, phi, y)
    for l in range(NR):
        for i in range(NA - 1, 0, -1):
            buf[O_XS + i * NR + l] = buf[O_XS + (i - 1) * NR + l]
        st = buf[O_YST + l]
        sr = buf[O_YSR + l]
        if output_error:
            buf[O_XS + l] = yp[l] if st == sr else yp[l] * st / sr
        else:
            buf[O_XS + l] = y[l] / sr
    for j in range(NM):
        for i in range(NB - 1, 0, -1):
            buf[O_US + i * NM + j] = buf[O_US + (i - 1) * NM + j]
        buf[O_US + j] = u[j] / buf[O_USC + j]
    return used


def _run_loops(Y, U, buf, count0, output_error, warm, H_alpha, H_beta, H_yp, H_err):
    N = Y.shape[0]
    yp = np.empty(NR)
    phi = np.empty(NT)
    f = np.empty(NT)
    v = np.empty(NT)
    K = np.empty(NT)
    n_up = 0
    for k in range(N):
        n_up += _sample_loops(buf, Y[k], U[k], yp, phi, f, v, K, count0 + k, output_error, warm)
        for a in range(NA):
            H_alpha[k, a] = buf[O_TH + a]
        for a in range(NA, NT):
            H_beta[k, a - NA] = buf[O_TH + a]
        for l in range(NR):
            ypl = yp[l] * buf[O_YST + l]
            H_yp[k, l] = ypl
            H_err[k, l] = Y[k, l] - ypl
    return n_up


def _step_loops(buf, y, u, out, count, output_error, warm):
    if y.shape[0] != NR or u.shape[0] != NM or out.shape[0] < 2 * NR:
        return -1
    for l in range(NR):
        if not np.isfinite(y[l]):
            return -1
    for j in range(NM):
        if not np.isfinite(u[j]):
            return -1
    yp = np.empty(NR)
    phi = np.empty(NT)
    f = np.empty(NT)
    v = np.empty(NT)
    K = np.empty(NT)
    used = _sample_loops(buf, y, u, yp, phi, f, v, K, count, output_error, warm)
    for l in range(NR):
        ypl = yp[l] * buf[O_YST + l]
        out[l] = ypl
        out[NR + l] = y[l] - ypl
    return used


# ---------------------------------------------------------------------------------------------
# source generation
# ---------------------------------------------------------------------------------------------

_JIT = '@nb.njit(cache=True, nogil=True, error_model="numpy")'


def _header(n, nb_, m, r, form) -> list[str]:
    lay = rls_layout(n, nb_, m, r)
    names = dict(TH="theta", U="U", D="D", R="R", Z="z", XS="XS", US="US", YSR="ysr",
                 YST="yst", USC="us", **{s: s.lower() for s in _SCALARS})
    S = [f'"""Generated by equivsys.identify._rls_kernels ({form} form, RLS n={n} nb={nb_} '
         f'm={m} r={r}, v{GENERATOR_VERSION})."""', "import numba as nb", "import numpy as np",
         "", f"NA = {n}", f"NB = {nb_}", f"NM = {m}", f"NR = {r}", f"NT = {lay['nt']}",
         f"K0 = {max(n, nb_)}", f"RANK_TOL = {RANK_TOL!r}"]
    S += [f"O_{k} = {lay[v][0]}" for k, v in names.items()]
    return S + [""]


def _functions(*funcs) -> list[str]:
    out = []
    for fn in funcs:
        out += ["", _JIT, inspect.getsource(fn)]
    return out


def _loops_source(n, nb_, m, r) -> str:
    S = _header(n, nb_, m, r, "loop")
    S += _functions(_absorb, _finish, _init_sample, _sample_loops, _run_loops)
    S += ["", _JIT.replace("@nb.njit(", f"@nb.njit({STEP_SIGNATURE}, "),
          inspect.getsource(_step_loops)]
    S += ["run = _run_loops", "step = _step_loops"]
    return "\n".join(S) + "\n"


def _straight_body(n, nb_, m, r, yv, uv) -> list[str]:
    """Statements of one sample with every state entry in a local (order of _sample_loops).

    Locals: ``t{a}`` theta, ``u{i}_{j}`` U (i < j), ``d{a}`` D, ``x{i}_{l}`` XS, ``v{i}_{j}``
    US, scales ``sr{l}``/``st{l}``/``su{j}``. Structurally zero regressor entries are left
    out of the sums (adding an exact zero changes nothing but the sign of a zero).
    """
    nt = n + nb_ * r * m
    L: list[str] = []
    add = L.append

    def phi_terms(l):
        """``{a: expression}`` of the non-zero entries of output l's regressor."""
        out = {i: f"x{i}_{l}" for i in range(n)}
        for i in range(nb_):
            for j in range(m):
                out[n + (i * r + l) * m + j] = f"v{i}_{j}"
        return out

    for l in range(r):
        add("acc = 0.0")
        for i in range(n):
            add(f"acc += t{i} * x{i}_{l}")
        for i in range(nb_):
            for j in range(m):
                add(f"acc += t{n + (i * r + l) * m + j} * v{i}_{j}")
        add(f"yp{l} = acc")
    add("used = 0")
    add(f"if warm == 0 or cnt >= {max(n, nb_)}:")
    add("    used = 1")
    add("    if ini != 0.0:")
    add("        if lam != 1.0:")
    add("            dm = d0")
    for a in range(1, nt):
        add(f"            if d{a} > dm:")
        add(f"                dm = d{a}")
    add("            if dm <= plim:")
    for a in range(nt):
        add(f"                d{a} *= ilam")
    for l in range(r):
        ph = phi_terms(l)
        if l == 0:
            add(f"        e = {yv(l)} / st{l} - yp{l}")
        else:
            add(f"        e = {yv(l)} / st{l}")
            for a in sorted(ph):
                add(f"        e -= {ph[a]} * t{a}")
        for j in range(nt):
            add(f"        f{j} = {ph.get(j, '0.0')}")
            for i in range(j):
                if i in ph:
                    add(f"        f{j} += u{i}_{j} * {ph[i]}")
            add(f"        w{j} = d{j} * f{j}")
        add("        b = 1.0")
        add("        rbo = 1.0")
        for j in range(nt):
            add("        bo = b")
            add(f"        b = bo + f{j} * w{j}")
            add("        rb = 1.0 / b")
            add(f"        d{j} = d{j} * (bo * rb)")
            add(f"        lm = -f{j} * rbo")
            for i in range(j):
                add(f"        tmp = u{i}_{j}")
                add(f"        u{i}_{j} = tmp + lm * K{i}")
                add(f"        K{i} += w{j} * tmp")
            add(f"        K{j} = w{j}")
            add("        rbo = rb")
        add("        g = e * rbo")
        for a in range(nt):
            add(f"        t{a} += K{a} * g")
    add("    else:")
    add(f"        phi = np.empty({nt})")
    add(f"        ybuf = np.empty({r})")
    for _name, loc, idx in _store_slots(n, nb_, m, r):
        add(f"        buf[{idx}] = {loc}")
    for l in range(r):
        add(f"        ybuf[{l}] = {yv(l)}")
    add("        if _init_sample(buf, phi, ybuf):")
    for _name, loc, idx in _state_slots(n, nb_, m, r):
        add(f"            {loc} = buf[{idx}]")
    for l in range(r):
        for i in range(n - 1, 0, -1):
            add(f"x{i}_{l} = x{i - 1}_{l}")
        add("if output_error:")
        add(f"    x0_{l} = yp{l} if st{l} == sr{l} else yp{l} * st{l} / sr{l}")
        add("else:")
        add(f"    x0_{l} = {yv(l)} / sr{l}")
    for j in range(m):
        for i in range(nb_ - 1, 0, -1):
            add(f"v{i}_{j} = v{i - 1}_{j}")
        add(f"v0_{j} = {uv(j)} / su{j}")
    return L


def _store_slots(n, nb_, m, r):
    lay = rls_layout(n, nb_, m, r)
    for i in range(n):
        for l in range(r):
            yield "XS", f"x{i}_{l}", lay["XS"][0] + i * r + l
    for i in range(nb_):
        for j in range(m):
            yield "US", f"v{i}_{j}", lay["US"][0] + i * m + j


def _state_slots(n, nb_, m, r):
    """The locals reloaded after the exact start (estimate, factors, windup limit, flag)."""
    lay = rls_layout(n, nb_, m, r)
    nt = lay["nt"]
    for a in range(nt):
        yield "theta", f"t{a}", lay["theta"][0] + a
        yield "D", f"d{a}", lay["D"][0] + a
    for j in range(nt):
        for i in range(j):
            yield "U", f"u{i}_{j}", lay["U"][0] + j * (j - 1) // 2 + i
    yield "plim", "plim", lay["plim"][0]
    yield "init", "ini", lay["init"][0]


def _all_slots(n, nb_, m, r):
    """(local, buffer index, written back) for every scalar the straight-line code keeps."""
    lay = rls_layout(n, nb_, m, r)
    for _, loc, idx in _state_slots(n, nb_, m, r):
        yield loc, idx, True
    for _, loc, idx in _store_slots(n, nb_, m, r):
        yield loc, idx, True
    for l in range(r):
        yield f"sr{l}", lay["ysr"][0] + l, False
        yield f"st{l}", lay["yst"][0] + l, False
    for j in range(m):
        yield f"su{j}", lay["us"][0] + j, False
    for s in ("lam", "ilam"):
        yield s, lay[s][0], False


def _straight_source(n, nb_, m, r) -> str:
    nt = n + nb_ * r * m
    S = _header(n, nb_, m, r, "straight-line")
    S += _functions(_absorb, _finish, _init_sample)
    loads = [f"    {loc} = buf[{idx}]" for loc, idx, _ in _all_slots(n, nb_, m, r)]
    saves = [f"    buf[{idx}] = {loc}" for loc, idx, w in _all_slots(n, nb_, m, r) if w]
    zeros = [f"    K{a} = 0.0" for a in range(nt)]
    S += ["", _JIT,
          "def run(Y, U, buf, count0, output_error, warm, H_alpha, H_beta, H_yp, H_err):",
          "    N = Y.shape[0]", "    n_up = 0"] + loads + zeros
    S.append("    for k in range(N):")
    S.append("        cnt = count0 + k")
    S += ["        " + s for s in _straight_body(n, nb_, m, r, lambda l: f"Y[k, {l}]",
                                                 lambda j: f"U[k, {j}]")]
    S.append("        n_up += used")
    for a in range(nt):
        S.append(f"        H_alpha[k, {a}] = t{a}" if a < n else
                 f"        H_beta[k, {a - n}] = t{a}")
    for l in range(r):
        S += [f"        ypl = yp{l} * st{l}", f"        H_yp[k, {l}] = ypl",
              f"        H_err[k, {l}] = Y[k, {l}] - ypl"]
    S += saves + ["    return n_up", "", "",
                  _JIT.replace("@nb.njit(", f"@nb.njit({STEP_SIGNATURE}, "),
                  "def step(buf, y, u, out, count, output_error, warm):",
                  f"    if y.shape[0] != {r} or u.shape[0] != {m} or out.shape[0] < {2 * r}:",
                  "        return -1",
                  f"    for l in range({r}):", "        if not np.isfinite(y[l]):",
                  "            return -1",
                  f"    for j in range({m}):", "        if not np.isfinite(u[j]):",
                  "            return -1",
                  "    cnt = count"]
    S += loads + zeros
    S += ["    " + s for s in _straight_body(n, nb_, m, r, lambda l: f"y[{l}]",
                                             lambda j: f"u[{j}]")]
    for l in range(r):
        S += [f"    ypl = yp{l} * st{l}", f"    out[{l}] = ypl", f"    out[{r + l}] = y[{l}] - ypl"]
    S += saves + ["    return used"]
    return "\n".join(S) + "\n"


def straight_line(n: int, nb_: int, m: int, r: int) -> bool:
    """Whether these sizes have a straight-line form (at most :data:`MAX_STRAIGHT`
    parameters)."""
    return n + nb_ * r * m <= MAX_STRAIGHT


@functools.cache
def _source(n: int, nb_: int, m: int, r: int, straight: bool) -> tuple[str, str]:
    """``(stem, source)`` of the straight-line or the loop form."""
    if straight:
        return f"rls_sl_{n}_{nb_}_{m}_{r}", _straight_source(n, nb_, m, r)
    return f"rls_lp_{n}_{nb_}_{m}_{r}", _loops_source(n, nb_, m, r)


def rls_ready(n: int, nb_: int, m: int, r: int, func: str) -> bool:
    """Whether the straight-line ``func`` (``"run"`` or ``"step"``) of these sizes exists and
    costs no compilation: compiled in this process or cached on disk
    (:func:`equivsys.identify._kernel_choice.ready`)."""
    from equivsys.identify._kernel_choice import ready

    return straight_line(n, nb_, m, r) and ready(*_source(n, nb_, m, r, True), func)


@functools.cache
def rls_kernels(n: int, nb_: int, m: int, r: int, specialize: bool = True):
    """``(run, step)`` for these sizes: straight-line when small (and ``specialize``), loops
    otherwise.

    ``run(Y, U, buf, count0, output_error, warm, H_alpha, H_beta, H_yp, H_err) -> samples
    used`` (``H_beta`` of shape (N, n_beta r m)) and
    ``step(buf, y, u, out, count, output_error, warm) -> 1/0`` (used or not) or ``-1`` (bad
    shape or non-finite y or u; nothing changed).
    """
    mod = _load_source(*_source(n, nb_, m, r, specialize and straight_line(n, nb_, m, r)))
    return mod.run, mod.step
