"""Events as labs write them (issue 22 item 5): the C3D EVENT group read under the usual
labels without a mapping; two releases, an events file's unknown or repeated names and a
mapping's label found nowhere refused, naming the file and the names it knows."""

from __future__ import annotations

import ezc3d
import pytest

from anglesim.recording.errors import RecordingError
from anglesim.recording.lab_events import read_events_file
from anglesim.recording.trial import prepare_trial, trial_path

CONTACT_S, RELEASE_S = 0.0233333, 0.13  # reference:1 by the paper's rules


def _with_events(path, events) -> None:  # noqa: ANN001
    c3d = ezc3d.c3d(str(trial_path("reference:1")))
    for context, label, time in events:
        c3d.add_event([0, time], context=context, label=label)
    c3d.write(str(path))


def test_the_usual_c3d_labels_date_the_events_without_a_mapping(tmp_path):
    path = tmp_path / "nexus.c3d"
    # A gait-like group: an earlier strike of the front foot, its foot off, the delivery's strike.
    _with_events(path, [("Left", "Foot Strike", 0.005), ("Left", "Foot Off", 0.012), ("Left", "Foot Strike", CONTACT_S),
                        ("Right", "Foot Off", 0.02), ("General", "Ball Release", RELEASE_S)])
    trial = prepare_trial(path)
    assert trial.metadata["events_from"] == {"front_foot_contact": "the recording's EVENT group ('Left Foot Strike')",
                                             "ball_release": "the recording's EVENT group ('General Ball Release')"}
    period = trial.frame_interval_s
    assert -1e-6 <= trial.t_start - CONTACT_S < period  # the last strike before the release
    assert -1e-6 <= trial.ball_release_time_s - RELEASE_S < period


def test_release_alone_is_read_under_general_release(tmp_path):
    path = tmp_path / "release.c3d"
    _with_events(path, [("General", "Release", RELEASE_S)])
    trial = prepare_trial(path)
    assert trial.metadata["events_from"]["ball_release"] == "the recording's EVENT group ('General Release')"
    assert trial.metadata["events_from"]["front_foot_contact"].startswith("the 25 N rule")


def test_two_releases_are_refused_naming_the_file(tmp_path):
    path = tmp_path / "twice.c3d"
    _with_events(path, [("General", "Ball Release", RELEASE_S), ("General", "Ball Release", 0.15)])
    with pytest.raises(RecordingError, match=r"^twice.c3d: series 'EVENT 'General Ball Release'' is written 2 times"):
        prepare_trial(path)


def test_an_events_file_names_only_what_it_knows(tmp_path):
    path = tmp_path / "events.csv"
    path.write_text("event,time_s\nFoot Plant,0.02\nball_release,0.13\n")
    assert read_events_file(path, {"front_foot_contact": "Foot Plant"}) == {"front_foot_contact": 0.02,
                                                                            "ball_release": 0.13}
    with pytest.raises(RecordingError, match=r"^events.csv: series 'Foot Plant' is not an event this events file can "
                                             r"name at frame 1 \(the names it knows: ball_release, front_foot_contact\)"):
        read_events_file(path, {})
