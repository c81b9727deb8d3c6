"""The straight-line form of the RLS kernels (:mod:`equivsys.identify._rls_kernels`).

The statements of one sample of ``_sample_loops`` (same operations, same order), written out
for one size with every coefficient, store entry and covariance factor in a local scalar; the
exact-start functions (``_absorb``, ``_finish``, ``_init_sample``) are copied verbatim, as in
the loop form; :mod:`equivsys.identify._rls_kernels` passes them in (with the layout and the
decorators), so that this module imports nothing of it.
"""

from __future__ import annotations


def _straight_body(lay, n, nb_, m, r, yv, uv) -> list[str]:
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
    for _name, loc, idx in _store_slots(lay, n, nb_, m, r):
        add(f"        buf[{idx}] = {loc}")
    for l in range(r):
        add(f"        ybuf[{l}] = {yv(l)}")
    add("        if _init_sample(buf, phi, ybuf):")
    for _name, loc, idx in _state_slots(lay, n, nb_, m, r):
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


def _store_slots(lay, n, nb_, m, r):
    for i in range(n):
        for l in range(r):
            yield "XS", f"x{i}_{l}", lay["XS"][0] + i * r + l
    for i in range(nb_):
        for j in range(m):
            yield "US", f"v{i}_{j}", lay["US"][0] + i * m + j


def _state_slots(lay, n, nb_, m, r):
    """The locals reloaded after the exact start (estimate, factors, windup limit, flag)."""
    nt = lay["nt"]
    for a in range(nt):
        yield "theta", f"t{a}", lay["theta"][0] + a
        yield "D", f"d{a}", lay["D"][0] + a
    for j in range(nt):
        for i in range(j):
            yield "U", f"u{i}_{j}", lay["U"][0] + j * (j - 1) // 2 + i
    yield "plim", "plim", lay["plim"][0]
    yield "init", "ini", lay["init"][0]


def _all_slots(lay, n, nb_, m, r):
    """(local, buffer index, written back) for every scalar the straight-line code keeps."""
    for _, loc, idx in _state_slots(lay, n, nb_, m, r):
        yield loc, idx, True
    for _, loc, idx in _store_slots(lay, n, nb_, m, r):
        yield loc, idx, True
    for l in range(r):
        yield f"sr{l}", lay["ysr"][0] + l, False
        yield f"st{l}", lay["yst"][0] + l, False
    for j in range(m):
        yield f"su{j}", lay["us"][0] + j, False
    for s in ("lam", "ilam"):
        yield s, lay[s][0], False


def straight_source(n, nb_, m, r, lay, prelude, jit, step_jit) -> str:
    """Source of the straight-line module (``run`` and ``step``) for these sizes.

    ``lay`` is the packed layout (``rls_layout``), ``prelude`` the module's first lines (the
    sizes and offsets, and the exact-start functions), ``jit`` and ``step_jit`` the decorators
    of ``run`` and of the fixed-signature ``step``.
    """
    nt = n + nb_ * r * m
    S = list(prelude)
    loads = [f"    {loc} = buf[{idx}]" for loc, idx, _ in _all_slots(lay, n, nb_, m, r)]
    saves = [f"    buf[{idx}] = {loc}" for loc, idx, w in _all_slots(lay, n, nb_, m, r) if w]
    zeros = [f"    K{a} = 0.0" for a in range(nt)]
    S += ["", jit,
          "def run(Y, U, buf, count0, output_error, warm, H_alpha, H_beta, H_yp, H_err):",
          "    N = Y.shape[0]", "    n_up = 0"] + loads + zeros
    S.append("    for k in range(N):")
    S.append("        cnt = count0 + k")
    S += ["        " + s for s in _straight_body(lay, n, nb_, m, r, lambda l: f"Y[k, {l}]",
                                                 lambda j: f"U[k, {j}]")]
    S.append("        n_up += used")
    for a in range(nt):
        S.append(f"        H_alpha[k, {a}] = t{a}" if a < n else
                 f"        H_beta[k, {a - n}] = t{a}")
    for l in range(r):
        S += [f"        ypl = yp{l} * st{l}", f"        H_yp[k, {l}] = ypl",
              f"        H_err[k, {l}] = Y[k, {l}] - ypl"]
    S += saves + ["    return n_up", "", "",
                  step_jit,
                  "def step(buf, y, u, out, count, output_error, warm):",
                  f"    if y.shape[0] != {r} or u.shape[0] != {m} or out.shape[0] < {2 * r}:",
                  "        return -1",
                  f"    for l in range({r}):", "        if not np.isfinite(y[l]):",
                  "            return -1",
                  f"    for j in range({m}):", "        if not np.isfinite(u[j]):",
                  "            return -1",
                  "    cnt = count"]
    S += loads + zeros
    S += ["    " + s for s in _straight_body(lay, n, nb_, m, r, lambda l: f"y[{l}]",
                                             lambda j: f"u[{j}]")]
    for l in range(r):
        S += [f"    ypl = yp{l} * st{l}", f"    out[{l}] = ypl", f"    out[{r + l}] = y[{l}] - ypl"]
    S += saves + ["    return used"]
    return "\n".join(S) + "\n"
