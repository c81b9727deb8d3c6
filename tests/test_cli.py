"""Command line: list, run (run folder complete and reproducible), reproduce."""

import json

from equivsys.cli import main


def test_list(capsys):
    assert main(["list"]) == 0
    assert "first-order-demo" in capsys.readouterr().out


def test_run_writes_a_complete_self_describing_folder(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "first-order-demo", "--out", str(out), "--seed", "3"]) == 0
    for f in ("summary.json", "timeseries.csv", "parameters.csv", "signals.png", "parameters.png"):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["seed"] == 3 and s["scenario_as_run"]["name"] == "first-order-demo"
    assert "numpy" in s["versions"]
    first = (out / "timeseries.csv").read_bytes()
    assert main(["run", "first-order-demo", "--out", str(out), "--seed", "3",
                 "--overwrite"]) == 0
    assert (out / "timeseries.csv").read_bytes() == first
    assert not list(out.glob(".*.tmp"))


def test_run_bad_scenario_file(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\nkind = "identification"\n')
    assert main(["run", str(p)]) == 2
    assert "bad.toml: plant: required table is missing" in capsys.readouterr().err


def test_reproduce_table_3_2(tmp_path, capsys):
    assert main(["reproduce", "table-3.2", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "table-3.2.md").is_file()


def test_interrupted_run_leaves_no_partial_outputs(tmp_path, monkeypatch):
    """An interrupted run leaves no half-written output files."""
    import equivsys.report.figures as figures

    def boom(result):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "identification_figures", boom)
    out = tmp_path / "run"
    assert main(["run", "first-order-demo", "--out", str(out)]) == 130
    assert list(out.iterdir()) == []


def test_closed_loop_run_folder_and_reproducibility(tmp_path):
    """A closed-loop run writes the fixed columns; the same seed gives identical outputs."""
    out = tmp_path / "sc"
    assert main(["run", "spacecraft-exact-2", "--out", str(out), "--seed", "5"]) == 0
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[:6] == ["t [time units]", "y_1 [–]", "y_com_1 [–]", "u_1 [–]",
                          "y_plant_1 [–]", "y_sensor_1 [–]"]
    for f in ("summary.json", "response.png", "merit.png"):
        assert (out / f).is_file()
    first = (out / "timeseries.csv").read_bytes()
    assert main(["run", "spacecraft-exact-2", "--out", str(out), "--seed", "5",
                 "--overwrite"]) == 0
    assert (out / "timeseries.csv").read_bytes() == first


def test_an_adaptive_run_summary_records_the_settings_it_decided_with(tmp_path):
    """Found by a new user: a run folder could not explain "changes 0" (no sigma_c goal, no
    limits, no weights in summary.json). An adaptive run's metrics now hold the settings in
    force: the goal, the decision interval, the limits (derived ones included; an infinite
    one as null) and the design weights."""
    import json

    from equivsys.scenarios import build_controller, load_scenario

    assert main(["--quiet", "run", "oscillator-gain-loss", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "summary.json").read_text())["metrics"]
    ctl = build_controller(load_scenario("oscillator-gain-loss"))
    assert m["setting_sigma_c_goal"] == ctl.cfg.sigma_c_goal
    assert m["setting_decision_interval_s"] == ctl.cfg.decision_interval_s
    assert m["setting_u_limit"] == ctl.limits.u_limit and m["setting_u_limit"] is not None
    assert m["setting_rho_filter"] == ctl.design["rho_filter"]


def test_list_says_where_the_builtin_scenario_files_are(capsys):
    """Found by a new user: neither ``equivsys list`` nor the docs said where the built-in
    TOML files live (to copy one as the start of your own); the first line names the folder,
    and the files are there."""
    from importlib import resources
    from pathlib import Path

    from equivsys.scenarios import builtin_scenarios

    assert main(["list"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    folder = Path(str(resources.files("equivsys.scenarios")))
    assert str(folder) in first
    assert all((folder / f"{name}.toml").is_file() for name in builtin_scenarios())


def test_run_summary_names_the_key_behind_a_refusal_and_the_window_values(tmp_path, capsys):
    """Found by a new user: the terminal said only "rejected at 100"; the reason, and which
    [supervisor] key sets the check, were in summary.json alone, and the per-window sigma_c
    that Table 6.1 compares was not printed. The model-building run with the current-model
    check at its default refuses the second add (docs/chapter6.md, stage F)."""
    from importlib import resources

    text = (resources.files("equivsys.scenarios") / "spacecraft-model-building.toml").read_text()
    assert "current_tol = 1e9\n" in text
    p = tmp_path / "mb.toml"
    p.write_text(text.replace("current_tol = 1e9\n", ""))
    assert main(["run", str(p), "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "refused at 100 time units: add-mode: current: " in out
    assert "(set by [supervisor] current_tol; 1e9: off)" in out
    metrics = json.loads((tmp_path / "run" / "summary.json").read_text())["metrics"]
    assert f"50-100: {metrics['sigma_c_50_100s']:.4g} (thesis 0.131)" in out
