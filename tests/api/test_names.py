"""The grammar of names (``anglesim.model.names``): trial specs and per-trial parameter names.

Every form a user can write is parsed and written back as it was; a malformed one is
refused with a message that names it; the per-trial names a search, its checkpoint and
its results use are the strings they were before the grammar was one type.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from anglesim.model.names import TrialParameterName, TrialSpec, is_synthetic_spec, trial_parameter, value_of
from anglesim.model.parameters import parameter_unit
from anglesim.model.trial import TRIAL_VALUE_NAMES


@pytest.mark.parametrize("text, kind, number, path", [
    ("reference:1", "reference", 1, ""),
    ("reference:12", "reference", 12, ""),
    ("synthetic:1", "synthetic", 1, ""),
    ("synthetic:3", "synthetic", 3, ""),
    ("bowl_02.c3d", "file", 0, "bowl_02.c3d"),
    ("lab/day 1/bowl_02.trc", "file", 0, "lab/day 1/bowl_02.trc"),
    ("/data/serve.csv", "file", 0, "/data/serve.csv"),
    ("C:/lab/a.c3d", "file", 0, "C:/lab/a.c3d"),       # a colon of another kind: a path
    ("take:3.c3d", "file", 0, "take:3.c3d"),
    ("references/bowl.c3d", "file", 0, "references/bowl.c3d"),
])
def test_every_form_of_a_spec_round_trips(text, kind, number, path):
    spec = TrialSpec.parse(text)
    assert (spec.kind, spec.number, spec.path) == (kind, number, path)
    assert str(spec) == text
    assert TrialSpec.parse(str(spec)) == spec
    assert TrialSpec.parse(spec) is spec
    assert spec.is_synthetic == (kind == "synthetic") and spec.is_reference == (kind == "reference")


def test_a_path_object_is_a_file_whatever_its_name():
    spec = TrialSpec.parse(Path("reference:1"))
    assert spec.kind == "file" and str(spec) == "reference:1"


@pytest.mark.parametrize("text", ["reference:0", "reference:", "reference:x", "reference:1.5", "reference:-1",
                                  "synthetic:0", "synthetic:x", "synthetic:", "synthetic", "reference",
                                  "synthetic:١"])
def test_a_malformed_spec_is_refused_naming_it(text):
    with pytest.raises(ValueError) as caught:
        TrialSpec.parse(text)
    message = str(caught.value)
    assert repr(text) in message
    assert f"{text.partition(':')[0]}:1" in message  # and says how to write it
    assert not is_synthetic_spec(text)


def test_an_empty_spec_is_refused():
    with pytest.raises(ValueError, match="trial ''"):
        TrialSpec.parse("")


def test_a_bare_word_that_is_a_file_is_the_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "reference").write_text("")
    assert TrialSpec.parse("reference") == TrialSpec("file", path="reference")


@pytest.mark.parametrize("trial", ["bowl_02", "synthetic1", "take:3", "a.b", "day 1"])
@pytest.mark.parametrize("value", TRIAL_VALUE_NAMES)
def test_a_per_trial_name_round_trips(trial, value):
    name = TrialParameterName(trial, value)
    assert str(name) == f"{trial}:{value}" == trial_parameter(trial, value)  # the strings checkpoints hold
    assert TrialParameterName.parse(str(name)) == name
    assert TrialParameterName.is_per_trial(str(name))
    assert value_of(str(name)) == value


@pytest.mark.parametrize("name, named", [
    ("initial_com_velocity_x", "write <trial>:<value>"),            # no trial
    (":ball_release_time", "no trial before the colon"),
    ("bowl_02:ball_speed", "'ball_speed' is not a per-trial value"),
    ("bowl_02:", "'' is not a per-trial value"),
    ("toe.vertical_stiffness", "write <trial>:<value>"),           # a shared parameter
])
def test_a_malformed_per_trial_name_is_refused_naming_it(name, named):
    with pytest.raises(ValueError) as caught:
        TrialParameterName.parse(name)
    assert name in str(caught.value) and named in str(caught.value)
    assert not TrialParameterName.is_per_trial(name)


def test_shared_names_are_not_per_trial_and_keep_their_units():
    assert value_of("toe.vertical_stiffness") == "toe.vertical_stiffness"
    assert parameter_unit("toe.vertical_stiffness") == "N/m"
    assert parameter_unit("take:3:initial_trunk_angular_velocity") == "rad/s"
    assert parameter_unit("a.b:ball_release_time") == "s"
    with pytest.raises(ValueError, match="bowl:ball_speed"):
        parameter_unit("bowl:ball_speed")


@pytest.fixture(scope="module")
def synthetic():
    from anglesim.simulation.trials import load_trial

    return load_trial("synthetic:1")


def test_load_trial_takes_each_form_and_refuses_a_malformed_one_naming_it(synthetic):
    from anglesim.recording.trial import reference_trials, trial_path
    from anglesim.simulation.trials import load_trial

    assert synthetic.is_synthetic and synthetic.name == "synthetic1"
    assert trial_path("reference:2") == trial_path(TrialSpec("reference", 2)) == reference_trials()[1]
    assert trial_path("lab/bowl.c3d") == Path("lab/bowl.c3d")
    for bad in ("synthetic:0", "reference:x", f"reference:{len(reference_trials()) + 1}"):
        with pytest.raises(ValueError, match=repr(bad)):
            load_trial(bad)
    with pytest.raises(ValueError, match="'synthetic:1': a synthetic trial has no recording file"):
        trial_path("synthetic:1")


def test_a_search_space_names_each_trials_values_as_before(synthetic):
    """A checkpoint and results.json hold these names: they are the strings of before."""
    from anglesim.model.description import load_model
    from anglesim.search.space import build_space

    space = build_space(load_model(), [synthetic])
    per_trial = [n for n in space.names if ":" in n]
    assert per_trial == [f"synthetic1:{v}" for v in TRIAL_VALUE_NAMES]
    shared, values = space.split(space.internal(space.start))
    assert dict(values[0]) == pytest.approx(dict(synthetic.values), rel=1e-12)
    assert set(shared) == set(space.names) - set(per_trial)


def test_a_study_refuses_a_malformed_spec_before_it_runs_naming_it(tmp_path, capsys):
    from anglesim.cli import main
    from anglesim.study.config import load_config

    assert main(["study", "--trials", "reference:1,synthetic:x", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "--trials: trial 'synthetic:x': write synthetic:1" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    config = tmp_path / "study.toml"
    config.write_text('[study]\ndetermination = ["reference:1", "reference:0"]\nevaluation = "reference:2"\n')
    with pytest.raises(ValueError, match=r"study.toml: \[study\] trial 'reference:0': write reference:1"):
        load_config(config)
