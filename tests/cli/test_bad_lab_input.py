"""A lab's bad input, one case (at least) of every class of docs/recordings.md's table
"Bad input and exit codes" (issue 22 items 1-7 and 10): the command's exit code and the
words its message must hold (the file at fault, the value, the names known).

The files are made from the bundled reference trial ``reference:1`` (300 Hz, one plate,
z up): its landmarks as a TRC in metres and its plate as a MOT, each then damaged in one
way. The table in the docs is read here, so that a class it lists without a case, or a
case whose exit code disagrees with it, fails.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from anglesim.cli import main

from tests.recording.lab_files import reference_recording, write_events, write_mot, write_trc

DOCS = Path(__file__).resolve().parents[2] / "docs" / "recordings.md"
RELEASE_FRAME, END_FRAME = 41, 51  # reference:1 (bowl_36) by the paper's rules (frames of the file)


@pytest.fixture(scope="module")
def d(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("lab_bad")
    reference = reference_recording(1)
    times, rate = reference.points.time_s, reference.points.rate_hz
    points = {n: np.asarray(reference.points[n]) for n in reference.points.names}
    write_trc(folder / "bowl.trc", times, points, rate_hz=rate)
    write_trc(folder / "noball.trc", times, {n: v for n, v in points.items() if n != "ball"}, rate_hz=rate)
    write_trc(folder / "fast_clock.trc", times / 10.0, points, rate_hz=rate * 10.0)  # 300 Hz labelled 3000 Hz
    # 300 Hz labelled 30 Hz, with neither plate nor ball marker: only the hand against a given speed shows it
    write_trc(folder / "slow_clock.trc", times * 10.0, {n: v for n, v in points.items() if n != "ball"},
              rate_hz=rate / 10.0)
    plate = reference.plates[0]
    write_mot(folder / "bowl.mot", [plate])
    write_mot(folder / "fast_clock.mot", [replace(plate, time_s=plate.time_s / 10.0, rate_hz=plate.rate_hz * 10.0)])
    write_mot(folder / "half_rate.mot", [replace(plate, time_s=plate.time_s * 2.0, rate_hz=plate.rate_hz / 2.0)])
    write_mot(folder / "pounds.mot", [replace(plate, force_N=plate.force_N * 0.0225, moment_Nm=plate.moment_Nm * 0.0225)])
    gap = np.array(plate.force_N)
    k = int(np.searchsorted(plate.time_s, 0.08))
    gap[k:k + 4, 2] = np.nan
    write_mot(folder / "gap.mot", [replace(plate, force_N=gap)])
    # the right hand's end 30 % farther from the wrist in the splines' frames after the phase, then inside it
    for name, frames in (("after_phase.trc", slice(END_FRAME + 3, None)), ("in_phase.trc", slice(20, 24))):
        changed = dict(points)
        wrist, hand = points["right_wrist"], points["right_hand"].copy()
        hand[frames] = wrist[frames] + 1.3 * (hand[frames] - wrist[frames])
        changed["right_hand"] = hand
        write_trc(folder / name, times, changed, rate_hz=rate)
    write_events(folder / "unknown.csv", {"front_foot_contact": 0.0233, "Foot Plant": 0.0233, "ball_release": 0.13})
    (folder / "twice.csv").write_text("event,time_s\nfront_foot_contact,0.0233\nball_release,0.13\n"
                                      "front_foot_contact,0.05\n")
    from anglesim.recording.mapping import default_mapping_path

    (folder / "labels.toml").write_text(default_mapping_path().read_text() + '\n[events]\nfront_foot_contact = "Foot Plant"\n')
    write_events(folder / "events.csv", {"front_foot_contact": 0.0233, "ball_release": 0.13})
    write_events(folder / "slow_events.csv", {"front_foot_contact": 0.233, "ball_release": 1.3})
    (folder / "axis.toml").write_text('vertical_axis = "y"\n')
    return folder


TRC = ["{d}/bowl.trc", "--forces", "{d}/bowl.mot", "--vertical-axis", "z"]

# (class in docs/recordings.md, command line with {d}, exit code, words the message holds)
CASES = [
    ("segment lengths", ["inspect", "{d}/in_phase.trc", "--forces", "{d}/bowl.mot", "--vertical-axis", "z"], 2,
     ["in_phase.trc", "right_hand", "is not constant"]),
    ("segment lengths", ["inspect", "{d}/after_phase.trc", "--forces", "{d}/bowl.mot", "--vertical-axis", "z"], 0,
     ["outside the scored phase (not used, not refused): right_hand", "off its phase median"]),
    ("segment lengths", ["simulate", "--trial", "{d}/after_phase.trc", "--forces", "{d}/bowl.mot", "--vertical-axis",
                         "z", "--no-plots", "--quiet", "--out", "{d}/after_phase_run"], 0, []),
    ("plane direction", ["inspect", *TRC, "--plane-direction=-1,0"], 2,
     ["bowl.trc", "plane_direction", "-1,0", "against the movement"]),
    ("ground height", ["inspect", *TRC, "--ground-height", "1.0"], 2,
     ["bowl.trc", "ground_height", "1 m is", "above the front foot's lowest contact point"]),
    ("force gap", ["inspect", "{d}/bowl.trc", "--forces", "{d}/gap.mot", "--vertical-axis", "z"], 2,
     ["gap.mot", "force z", "has a gap inside the simulated phase"]),
    ("events file", ["inspect", *TRC, "--events", "{d}/unknown.csv"], 2,
     ["unknown.csv", "'Foot Plant'", "the names it knows: ball_release, front_foot_contact"]),
    ("events file", ["inspect", *TRC, "--events", "{d}/twice.csv"], 2,
     ["twice.csv", "front_foot_contact", "is given twice, at 0.0233 s", "0.0500 s"]),
    ("mapping event label", ["inspect", "reference:1", "--mapping", "{d}/labels.toml"], 2,
     ["labels.toml", "events.front_foot_contact", "'Foot Plant'", "bowl_36.c3d does not hold",
      "Left Front Foot Contact"]),
    ("body", ["inspect", *TRC, "--mass-kg", "80"], 2, ["mass_kg and height_m", "only the mass is given"]),
    ("body", ["inspect", *TRC, "--mass-kg", "800", "--height-m", "1.8"], 2, ["mass_kg", "800 kg", "30-200 kg"]),
    ("ball speed", ["inspect", *TRC, "--ball-speed", "200"], 2,
     ["bowl.trc", "ball_speed", "200.0 m/s", "the ball marker flies at 40.6 m/s"]),
    ("ball speed", ["inspect", "{d}/noball.trc", "--forces", "{d}/bowl.mot", "--vertical-axis", "z",
                    "--events", "{d}/events.csv", "--ball-speed", "200"], 2, ["noball.trc", "ball_speed", "200.0 m/s, outside 5-75 m/s"]),
    ("ball speed", ["inspect", *TRC, "--ball-release-velocity", "20,-30"], 2,
     ["bowl.trc", "ball_release_velocity", "36.1 m/s", "more than 25 % or 15 deg apart"]),
    ("clock", ["inspect", "{d}/fast_clock.trc", "--forces", "{d}/fast_clock.mot", "--vertical-axis", "z"], 2,
     ["fast_clock.trc", "faster than a human body", "3000 Hz"]),
    ("clock", ["inspect", "{d}/slow_clock.trc", "--vertical-axis", "z", "--events", "{d}/slow_events.csv",
               "--ball-speed", "40"], 2,
     ["slow_clock.trc", "'right_hand' moves at 3.8 m/s at release", "0.09 of the given ball speed",
      "at frame 39 (t = 1.300 s)", "30 Hz"]),
    ("clock", ["inspect", "{d}/noball.trc", "--vertical-axis", "z", "--events", "{d}/events.csv",
               "--ball-speed", "40"], 0, ["the given speed along right_hand's velocity at the release frame"]),
    ("force time base", ["inspect", "{d}/bowl.trc", "--forces", "{d}/half_rate.mot", "--vertical-axis", "z"], 2,
     ["half_rate.mot", "'time'", "stamped at another rate"]),
    ("force size", ["inspect", "{d}/bowl.trc", "--forces", "{d}/pounds.mot", "--vertical-axis", "z"], 2,
     ["pounds.mot", "body weights, outside 0.5-15"]),
    ("vertical axis declared", ["inspect", "{d}/bowl.trc", "--forces", "{d}/bowl.mot", "--mapping", "{d}/axis.toml"], 2,
     ["bowl.mot", "axis.toml"]),
]


def _docs_table() -> dict[str, int]:
    """The classes of the docs' table "Bad input and exit codes" and their exit codes."""
    text = DOCS.read_text()
    section = text[text.index("## Bad input and exit codes"):]
    rows = re.findall(r"^\| ([a-z][a-z ]+?) \| (\d+) \|", section, flags=re.M)
    return {name: int(code) for name, code in rows}


def test_the_docs_table_and_the_cases_agree():
    table = _docs_table()
    assert table, "no table in docs/recordings.md"
    classes = {c for c, *_ in CASES}
    assert set(table) == classes, (set(table) ^ classes)
    for name, _, code, _ in CASES:
        if code == 2:
            assert table[name] == 2, name


@pytest.mark.parametrize("what, line, code, words", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_bad_lab_input(d, capsys, what, line, code, words):
    args = [a.format(d=d) for a in line]
    got = main(args)
    captured = capsys.readouterr()
    text = captured.out + captured.err
    assert got == code, text
    for word in words:
        assert word in text, (word, text)
    assert "Traceback" not in text
