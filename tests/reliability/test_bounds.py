"""Absurd sizes are refused before a run: integration substeps, the estimated memory and
output of a run (limits raised by --max-memory and --max-output), and the physical range of
every plant key, each with one line naming the file and the key."""

import tomllib
from importlib import resources

import pytest

from equivsys.cli import main
from equivsys.report.run_output import write_run
from equivsys.scenarios import ScenarioError, load_scenario, run_scenario, validate
from equivsys.scenarios.bounds import MAX_MEMORY_BYTES, check_limits, estimate_run


def _data(name):
    return tomllib.loads((resources.files("equivsys.scenarios") / f"{name}.toml").read_text())


def _write(tmp_path, d, name="big.toml"):
    import json

    def toml_value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(toml_value(x) for x in v) + "]"
        return json.dumps(v)

    lines = [f"{k} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict | list)
             or (isinstance(v, list) and v and not isinstance(v[0], dict))]
    for k, v in d.items():
        if isinstance(v, dict):
            lines += [f"[{k}]"] + [f"{kk} = {toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines += [f"[[{k}]]"] + [f"{kk} = {toml_value(vv)}" for kk, vv in item.items()]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def test_substeps_are_bounded(tmp_path, capsys):
    """Finding 6: [integration] substeps = 100000000 hung."""
    d = _data("helicopter-failure-fixed")
    d["integration"] = {"method": "rk2", "substeps": 100_000_000}
    assert main(["run", str(_write(tmp_path, d)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "big.toml: integration.substeps" in err
    d["integration"]["substeps"] = 1000
    d["sampling"]["duration_s"] = 50_000.0  # 10^6 samples x 1000 RK2 steps
    with pytest.raises(ScenarioError, match="integration.substeps: .* integration steps"):
        validate(d, "long.toml")


def test_run_size_is_estimated_and_refused_beyond_the_limit(tmp_path, capsys):
    """Finding 6: 5e7 samples were allowed; 5e6 already took 2.27 GB and 819 MB of output."""
    d = _data("first-order-demo")
    d["sampling"]["duration_s"] = 1e7  # 5e7 samples at 5 Hz
    path = _write(tmp_path, d)
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "big.toml: sampling: the run's estimated memory" in err
    assert "--max-memory raises it" in err and not out.exists()
    est = estimate_run(load_scenario(path))
    assert est.samples == 50_000_000 and est.memory_bytes > MAX_MEMORY_BYTES
    # the flags raise the limits (here checked without running)
    check_limits(load_scenario(path), max_memory=est.memory_bytes,
                 max_output=est.output_bytes)
    with pytest.raises(SystemExit) as info:
        main(["run", str(path), "--out", str(out), "--max-memory", "1G", "--max-output", "x"])
    assert info.value.code == 2
    assert "--max-output: expected a size" in capsys.readouterr().err


def test_output_estimate_bounds_the_files_written(tmp_path):
    """The estimate is an upper bound of what a run writes, within a factor of three."""
    for name, duration in (("helicopter-failure-fixed", 2000.0), ("first-order-demo", 4000.0)):
        d = _data(name)
        d["sampling"]["duration_s"] = duration
        sc = validate(d, name)
        out = tmp_path / name
        write_run(run_scenario(sc), out, figures=False)
        written = sum(p.stat().st_size for p in out.iterdir())
        est = estimate_run(sc).output_bytes - 2 * 1024 ** 2  # less the figures' allowance
        assert written <= est <= 3 * written, (name, written, est)


PLANT_CASES = [
    ("spacecraft-lms-3", ("plant", "chain", "springs"), [-2.0686, 1.3659],
     "plant.chain.springs[0]: expected a number > 0"),
    ("spacecraft-lms-3", ("plant", "chain", "masses"), [1.0, 0.0, 2.8],
     "plant.chain.masses[1]: expected a number > 0"),
    ("spacecraft-lms-3", ("plant", "chain", "zeta"), "0.005",
     "plant.chain.zeta: expected a finite number"),
    ("spacecraft-lms-3", ("plant", "chain", "zeta"), -0.1,
     "plant.chain.zeta: expected a number >= 0"),
    ("helicopter-failure", ("faults", 0, "B_scale"), 1e308,
     "faults[0].B_scale: expected a magnitude <= 1e+06"),
    ("helicopter-failure", ("plant", "A"), [[2.0, -2.0], [1.0, 1e300]],
     "plant.A[1][1]: expected a magnitude <= 1e+06"),
    ("helicopter-failure", ("plant", "x0"), [1e9, 0.0], "plant.x0[0]: expected a magnitude"),
    ("helicopter-failure", ("plant", "process_noise_std"), 1e300,
     "plant.process_noise_std: expected a magnitude"),
    ("helicopter-failure", ("faults", 0, "u_min"), 1.0, "faults[0].u_max: expected above u_min"),
    ("first-order-demo", ("identifier", "n"), 2,
     "identifier.n: 2 differs from the plant's order (1)"),
    ("first-order-demo", ("sampling", "rate_hz"), 1e-9, "sampling: rate_hz * duration_s"),
    # the nominal model of a [model] scenario has the plant's ranges
    ("oscillator-gain-loss", ("model", "modes", 0, "b"), 1e308, "model.modes[0].b: expected"),
    ("oscillator-gain-loss", ("model", "A"), [[1e300, 1.0], [-4.0, -0.08]],
     "model.A[0][0]: expected a magnitude <= 1e+06"),
]


@pytest.mark.parametrize("name, path, value, message", PLANT_CASES,
                         ids=[".".join(map(str, c[1])) + f"={c[2]!r}"[:20] for c in PLANT_CASES])
def test_plant_keys_have_physical_ranges(name, path, value, message):
    """Finding 6: a negative spring, a string zeta, B_scale = 1e308 or n = 2 on a
    first-order plant gave tracebacks (some after the whole simulation)."""
    d = _data(name)
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    if path == ("faults", 0, "u_min"):
        node["u_max"] = -1.0
    if path == ("model", "A"):  # the model as matrices instead of modes
        node.pop("modes")
        node.update(B=[[0.0], [4.0]], H=[[1.0, 0.0]])
    if path == ("identifier", "n"):
        d["identifier"].pop("alpha0")
        d["identifier"].pop("beta0")
    with pytest.raises(ScenarioError) as info:
        validate(d, "plant.toml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("plant.toml: ") and message in msg, msg
