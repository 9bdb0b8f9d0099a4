"""``anglesim fit`` and ``anglesim evaluate`` from the command line."""

from __future__ import annotations

import json
import tomllib

from anglesim.cli import main


def test_fit_then_evaluate_on_synthetic_trials(tmp_path, capsys):
    fit_dir = tmp_path / "fit"
    assert main(["fit", "synthetic:1", "synthetic:2", "--budget", "60", "--quiet", "--out", str(fit_dir)]) == 0
    fit = json.loads((fit_dir / "fit.json").read_text())
    assert fit["stage"] == "determination" and fit["evaluations"] == 60
    assert [s["trial"] for s in fit["scores"]] == ["synthetic1", "synthetic2"]
    with (fit_dir / "parameters.toml").open("rb") as f:
        assert "vertical_stiffness" in tomllib.load(f)["heel"]
    ev_dir = tmp_path / "ev"
    code = main(["evaluate", "synthetic:3", "--parameters", str(fit_dir / "parameters.toml"), "--budget", "30",
                 "--out", str(ev_dir)])
    assert code == 0
    ev = json.loads((ev_dir / "fit.json").read_text())
    assert ev["stage"] == "evaluation" and ev["shared"] == fit["shared"]
    out = capsys.readouterr().out
    assert "evaluation of TM on synthetic3" in out and "F1 %" in out


def test_fit_resumes_from_its_checkpoint(tmp_path):
    ckpt = tmp_path / "fit.ckpt"
    base = ["fit", "synthetic:1", "--quiet", "--seed", "4", "--checkpoint", str(ckpt)]
    main(base + ["--budget", "40", "--out", str(tmp_path / "a")])
    assert ckpt.exists()
    # a longer budget continues the finished search from where it stopped
    resumed = main(base + ["--budget", "80", "--resume", "--out", str(tmp_path / "b")])
    whole = ["fit", "synthetic:1", "--quiet", "--seed", "4", "--budget", "80", "--out", str(tmp_path / "c")]
    assert main(whole) == resumed
    b = json.loads((tmp_path / "b" / "fit.json").read_text())
    c = json.loads((tmp_path / "c" / "fit.json").read_text())
    assert b["evaluations"] == c["evaluations"] == 80
    assert b["objective"] == c["objective"] and b["shared"] == c["shared"]
    assert (tmp_path / "c" / "fit.ckpt").exists()  # checkpoints by default, in the output folder


def test_a_fit_that_is_not_a_success_exits_1_and_says_why_in_quiet_mode_too(tmp_path, capsys):
    # the heel's spring held at 10 cm, far longer than the heel is high: the foot sinks beyond
    # its 6 cm limit at every point searched, so the best point is penalised: no valid answer
    from anglesim.search.space import default_bounds_path

    bounds = tmp_path / "bounds.toml"
    bounds.write_text(default_bounds_path().read_text() + '\n[parameter."heel.natural_length"]\nfixed = 0.10\n')
    assert main(["fit", "synthetic:1", "--quiet", "--seed", "4", "--budget", "40", "--bounds", str(bounds),
                 "--out", str(tmp_path / "fit")]) == 1
    err = capsys.readouterr().err
    assert "not a success" in err and "penalties fired" in err
    fit = json.loads((tmp_path / "fit" / "fit.json").read_text())
    assert not fit["success"] and fit["problems"]
    assert (tmp_path / "fit" / "parameters.toml").read_text().startswith("# NOT A SUCCESS")


def test_unknown_trial_is_a_clear_error(tmp_path, capsys):
    assert main(["fit", "synthetic:x", "--out", str(tmp_path), "--quiet"]) == 2
    assert "synthetic:1, synthetic:2" in capsys.readouterr().err
