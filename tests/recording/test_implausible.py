"""Implausible recordings are refused, each with a message naming the file, the series and the frames.

Each case is a bundled reference trial spoiled the way a lab's export goes wrong; the
command line exits 2 (bad input) with the message (``anglesim inspect``), and the Python
API raises the RecordingError that carries it.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from anglesim.cli import main
from anglesim.recording.errors import RecordingError
from anglesim.recording.read import RecordingOptions
from anglesim.recording.trial import prepare_trial, trial_path

from .lab_files import reference_recording, rewrite_c3d, write_mot, write_trc

REFERENCE = trial_path("reference:1")


def _inspect(capsys, *args: str) -> tuple[int, str]:
    code = main(["inspect", *map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _c3d(tmp_path: Path, name: str, change) -> Path:
    return rewrite_c3d(REFERENCE, tmp_path / name, change)


def _trc_and_mot(tmp_path: Path, *, units: str = "m", scale: float = 1.0, points_change=None, plates=None):
    reference = reference_recording(1)
    points = {n: np.array(reference.points[n]) for n in reference.points.names}
    if points_change is not None:
        points_change(points)
    trc = write_trc(tmp_path / "bowl.trc", reference.points.time_s, points, rate_hz=reference.points.rate_hz,
                    units=units, scale=scale)
    mot = write_mot(tmp_path / "bowl_grf.mot", plates if plates is not None else reference.plates)
    return trc, mot


def test_the_reference_trial_itself_passes(capsys):
    code, text = _inspect(capsys, "reference:1")
    assert code == 0, text


def test_segment_lengths_not_constant_left_and_right_knees_swapped(tmp_path, capsys):
    def swap(labels, data):
        left, right = labels["LKJC"], labels["RKJC"]
        data[:, [left, right], :] = data[:, [right, left], :]

    code, text = _inspect(capsys, _c3d(tmp_path, "knees.c3d", swap))
    assert code == 2
    assert re.search(r"knees.c3d: series '(left|right)_(thigh|shank) length \(\w+ to \w+\)' is not constant", text)
    assert "at frames " in text and "tolerance 10 %" in text


def test_a_vertical_axis_pointing_down_is_refused(tmp_path, capsys):
    def upside_down(labels, data):
        data[2] *= -1.0

    code, text = _inspect(capsys, _c3d(tmp_path, "down.c3d", upside_down))
    assert code == 2
    assert "down.c3d: series 'vertical axis z' is against the body: head_top is on average -" in text
    assert "at frames " in text


def test_two_axes_swapped_against_the_plate_are_refused(tmp_path, capsys):
    def swapped(labels, data):
        data[[1, 2]] = data[[2, 1]]

    code, text = _inspect(capsys, _c3d(tmp_path, "swapped.c3d", swapped))
    assert code == 2
    assert "swapped.c3d: series 'vertical axis z' is against the body" in text


def test_a_plate_whose_force_is_along_another_axis_is_refused(tmp_path):
    from dataclasses import replace

    reference = reference_recording(1)
    plates = [replace(p, force_N=p.force_N[:, [0, 2, 1]]) for p in reference.plates]
    trc, mot = _trc_and_mot(tmp_path, plates=plates)
    with pytest.raises(RecordingError, match=r"bowl_grf.mot: series 'plate 0 (vertical )?force' is "
                                             r"(largest along y under load|negative along the vertical axis --vertical-axis z declares)"):
        prepare_trial(trc, options=RecordingOptions(forces=str(mot), vertical_axis="z"))


def test_a_frozen_marker_is_refused(tmp_path, capsys):
    def freeze(labels, data):
        data[:3, labels["LKJC"], 20:31] = data[:3, labels["LKJC"], 20:21]

    code, text = _inspect(capsys, _c3d(tmp_path, "frozen.c3d", freeze))
    assert code == 2
    assert "frozen.c3d: series 'left_knee' is frozen: the same coordinates in 11 consecutive frames at frames 20-30" in text


def test_a_marker_at_zero_is_refused(tmp_path):
    trc, mot = _trc_and_mot(tmp_path, points_change=lambda p: p["left_elbow"].__setitem__(slice(25, 28), 0.0))
    with pytest.raises(RecordingError, match=r"bowl.trc: series 'left_elbow' is exactly at \(0, 0, 0\) at frames 25-27"):
        prepare_trial(trc, options=RecordingOptions(forces=str(mot), vertical_axis="z"))


def test_left_and_right_crossing_the_plate_foot_are_refused(tmp_path, capsys):
    from anglesim.recording.mapping import default_mapping_path

    swapped = tmp_path / "sides_swapped.toml"
    text = default_mapping_path().read_text()
    swapped.write_text(text.replace("left_", "LEFT_").replace("right_", "left_").replace("LEFT_", "right_"))
    code, out = _inspect(capsys, REFERENCE, "--mapping", swapped)
    assert code == 2
    assert f"{REFERENCE.name}: series 'left foot' is" in out and re.search(r"the sides cross the plate foot at frame \d+ ", out)


def test_frames_stored_fewer_than_declared_are_refused(tmp_path, capsys):
    data = REFERENCE.read_bytes()
    truncated = tmp_path / "truncated.c3d"
    truncated.write_bytes(data[: int(0.8 * len(data))])
    code, text = _inspect(capsys, truncated)
    assert code == 2
    reference = reference_recording(1)
    n = len(reference.points.time_s)  # the frames of the bundled file (it changes with the set)
    found = re.search(r"truncated.c3d: series 'POINT:FRAMES' is (\d+) in the header but the file stores only "
                      r"(\d+) frames at frames (\d+)-(\d+)", text)
    assert found, text
    header, stored, first, last = (int(g) for g in found.groups())
    assert header == n and 0 < stored < n and first == stored and last == n - 1

    points = {k: np.array(reference.points[k]) for k in reference.points.names}
    trc = write_trc(tmp_path / "short.trc", reference.points.time_s, points, rate_hz=300.0, num_frames=80)
    with pytest.raises(RecordingError, match=rf"short.trc: series 'NumFrames' declares 80 frames but the file stores {n} "
                                             rf"at frames {n}-79"):
        prepare_trial(trc, options=RecordingOptions(vertical_axis="z"))
    mot = write_mot(tmp_path / "short.mot", reference.plates, rows=400)
    rows = len(reference.plates[0].time_s)
    with pytest.raises(RecordingError, match=rf"short.mot: series 'nRows' declares 400 rows but the file stores {rows}"):
        prepare_trial(trc.with_name("bowl.trc") if False else write_trc(tmp_path / "ok.trc", reference.points.time_s,
                                                                         points, rate_hz=300.0),
                      options=RecordingOptions(vertical_axis="z", forces=str(mot)))


def test_rates_disagreeing_between_points_and_analogs_are_refused(tmp_path):
    from dataclasses import replace

    reference = reference_recording(1)
    plate = reference.plates[0]
    times = np.arange(0.0, plate.time_s[-1], 1.0 / 1000.0)
    resampled = [plate.resample(times)]
    resampled = [replace(resampled[0], rate_hz=1000.0)]
    trc, mot = _trc_and_mot(tmp_path, plates=resampled)
    with pytest.raises(RecordingError, match=r"bowl_grf.mot: series 'time' is sampled at 1000 Hz, not an integer "
                                             r"multiple of the points' 300 Hz"):
        prepare_trial(trc, options=RecordingOptions(forces=str(mot), vertical_axis="z"))


def test_units_that_make_the_body_too_short_or_too_tall_are_refused(tmp_path):
    trc, mot = _trc_and_mot(tmp_path, units="mm")  # metres written, millimetres declared
    with pytest.raises(RecordingError, match=r"bowl.trc: series 'length units' make the body 0.00\d+ m tall .*outside "
                                             r"1-2.5 m"):
        prepare_trial(trc, options=RecordingOptions(forces=str(mot), vertical_axis="z"))
    tall, mot = _trc_and_mot(tmp_path, units="m", scale=1.5)  # a body one and a half times too tall
    with pytest.raises(RecordingError, match=r"series 'length units' make the body (2\.[5-9]|[3-9]\.)\d* m tall"):
        prepare_trial(tall, options=RecordingOptions(forces=str(mot), vertical_axis="z"))


def test_a_point_rate_too_low_for_the_phase_is_refused(tmp_path, capsys):
    # The bundled delivery at 30 Hz (every tenth frame): front-foot contact to release
    # holds 5 frames, where a quintic spline needs 6, so at least 35 Hz.
    from anglesim.recording.trial import PHASE_MIN_FRAMES, minimum_rate_hz

    reference = reference_recording(1)
    every = 10
    points = {n: np.array(reference.points[n])[::every] for n in reference.points.names}
    times = reference.points.time_s[::every]
    trc = write_trc(tmp_path / "slow.trc", times, points, rate_hz=reference.points.rate_hz / every)
    mot = write_mot(tmp_path / "slow_grf.mot", reference.plates)
    code, text = _inspect(capsys, trc, "--forces", mot, "--vertical-axis", "z")
    assert code == 2, text
    assert re.search(r"slow.trc: series 'point rate' is 30 Hz, too low for the phase: front-foot contact to ball "
                     r"release holds 5 frame\(s\) at frames 1-5 ", text), text
    found = re.search(r"a quintic spline needs (\d+) frames there, where F1 and F3 are scored: this phase, "
                      r"([\d.]+)-([\d.]+) s, needs at least ([\d.]+) Hz", text)
    assert found, text
    contact, release = float(found[2]), float(found[3])
    assert int(found[1]) == PHASE_MIN_FRAMES and float(found[4]) == float(f"{minimum_rate_hz(contact, release):.3g}")
    # the plate's onset to the hand-length rule's frame at 30 Hz: 0.11 s and up to a 33 ms frame more
    assert 30.0 < float(found[4]) < 50.0


def test_the_phase_needs_six_frames_from_contact_to_release(tmp_path):
    # At the bundled 300 Hz, a lab's events 5 frames apart leave 6 frames: enough; 4 apart, 5: not.
    reference = prepare_trial(REFERENCE)
    contact = reference.t_start
    for frames, ok in ((6, True), (5, False)):
        events = tmp_path / f"events_{frames}.csv"
        events.write_text(f"event,time_s\nfront_foot_contact,{contact!r}\n"
                          f"ball_release,{contact + (frames - 1) * reference.frame_interval_s!r}\n")
        if ok:
            trial = prepare_trial(REFERENCE, options=RecordingOptions(events=str(events)))
            assert round((trial.ball_release_time_s - trial.t_start) / trial.frame_interval_s) == frames - 1
        else:
            with pytest.raises(RecordingError, match=rf"is 300 Hz, too low for the phase: front-foot contact to "
                                                     rf"ball release holds {frames} frame\(s\)"):
                prepare_trial(REFERENCE, options=RecordingOptions(events=str(events)))
