"""A lab's joint-centre recording (issue 22, "shown by"): filtered joint centres and a
whole-body mass centre only, no foot, head or ball marker, no plate, handed over with a
mapping, an events file (the lab's own labels) and the athlete's mass and height.

Made from the bundled reference trial ``reference:1``: its joint centres written as a TRC
in mm under a lab's labels, the head top as a head centre 0.10 m below it (the mapping
adds the offset back, fixed in the lab frame), and the lab's mass centre (the bundled
model's segments on the joint centres, in 3D). It goes through ``inspect``,
``simulate`` and a tiny ``fit`` with exit 0; its plane lies within 3 degrees of its
mass-centre path; its first simulated sample carries no more force than the landmarks
demand, within 0.5 BW (``START_FORCE_TOLERANCE_BW``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from anglesim.cli import main
from anglesim.model.description import load_model
from anglesim.recording.inertia import model_mass_centre
from anglesim.recording.plane import Layout

from .lab_files import reference_recording, write_events, write_trc

#: The joint centres the bowler's model needs but the head top (written as a head centre).
_HEAD_OFFSET_M = 0.10
MASS_KG, HEIGHT_M = 80.0, 1.88


def _horizontal_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float)[:2], np.asarray(b, float)[:2]
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0))))


@pytest.fixture(scope="module")
def lab(tmp_path_factory) -> Path:
    """jc.trc (mm), mapping.toml, events.csv (the lab's labels), the mass centre's path (m)."""
    folder = tmp_path_factory.mktemp("jc_lab")
    reference = reference_recording(1)
    model = load_model()
    layout = Layout.from_model(model)
    names = [n for n in layout.landmark_names() if n != "head_top"]
    points = {f"JC_{n}": np.asarray(reference.points[n]) for n in names}
    points["HEAD_C"] = np.asarray(reference.points["head_top"]) - [0.0, 0.0, _HEAD_OFFSET_M]
    joint_centres = {n: np.asarray(reference.points[n]) for n in layout.landmark_names()}
    mass_centre = model_mass_centre(model, layout, joint_centres)
    points["CoM"] = mass_centre
    write_trc(folder / "jc.trc", reference.points.time_s, points, rate_hz=reference.points.rate_hz,
              units="mm", scale=1000.0)
    rules = "\n".join(f'{n} = "JC_{n}"' for n in names)
    (folder / "mapping.toml").write_text(
        f'vertical_axis = "z"\n\n[joint_centres]\n{rules}\n'
        f'head_top = {{ marker = "HEAD_C", offset_m = [0, 0, {_HEAD_OFFSET_M}] }}\n\n'
        '[markers]\nmass_centre = "CoM"\n\n[events]\nfront_foot_contact = "Foot Plant"\nball_release = "Release"\n')
    # The bundled trial's events by the paper's rules (25 N, the hand length), as the lab dated them.
    write_events(folder / "events.csv", {"Foot Plant": 0.0233333, "Release": 0.13})
    np.save(folder / "mass_centre.npy", mass_centre)
    return folder


def _run(capsys, *args: object) -> tuple[int, str]:
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _given(lab: Path) -> list[object]:
    return ["--mapping", lab / "mapping.toml", "--events", lab / "events.csv", "--mass-kg", MASS_KG,
            "--height-m", HEIGHT_M]


def test_a_joint_centre_recording_is_inspected_with_its_plane_on_its_mass_centre_path(lab, capsys):
    code, text = _run(capsys, "inspect", lab / "jc.trc", *_given(lab), "--json")
    assert code == 0, text
    summary = json.loads(text)
    contact, end = summary["phase"]["contact_frame"], summary["phase"]["end_frame"]
    path = np.load(lab / "mass_centre.npy")
    travel = path[end] - path[contact]
    assert _horizontal_angle_deg(summary["plane"]["forward"], travel) < 3.0
    assert "mass_centre" in summary["plane"]["from"]
    assert summary["body"]["mass_kg"] == MASS_KG and summary["body"]["approximate"] is True
    assert summary["score_components_omitted"] == ["F1", "F4"]


def test_a_joint_centre_recording_is_simulated_without_its_foot_pressed_in(lab, capsys, tmp_path):
    code, text = _run(capsys, "simulate", "--trial", lab / "jc.trc", *_given(lab), "--no-plots",
                      "--out", tmp_path / "sim")
    assert code == 0, text
    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    ground = summary["recording"]["ground"]
    assert ground["from"].startswith("the front foot at its natural lengths")
    demand = ground["landmarks_start_force_bw"]
    rows = np.genfromtxt(tmp_path / "sim" / "timeseries.csv", delimiter=",", names=True)
    weight = summary["athlete_mass_kg"] * 9.81
    first = float(rows["grf_y_N"][0]) / weight
    assert abs(first - demand) < 0.5, (first, demand)
    assert "starts compressed" not in text


def test_a_joint_centre_recording_is_fitted(lab, capsys, tmp_path):
    # 400 annealing evaluations (13 s): the paper's Table 2 values slide the foot (penalties),
    # the search finds a set without penalty, F = 3.93 (F2, F3 only) with seed 0; F under 6
    # leaves room for another CPU's last bits, and a diverged or penalised fit fails here.
    code, text = _run(capsys, "fit", lab / "jc.trc", *_given(lab), "--budget", 400, "--optimiser", "annealing",
                      "--quiet", "--out", tmp_path / "fit")
    assert code == 0, text
    fit = json.loads((tmp_path / "fit" / "fit.json").read_text())
    assert fit["success"] is True and fit["scores"][0]["penalties"] == {}
    assert fit["scores"][0]["F"] < 6.0
    assert fit["scores"][0]["omitted"] == ["F1", "F4"]
    recordings = json.loads((tmp_path / "fit" / "recordings.json").read_text())
    assert recordings[0]["body"]["mass_kg"] == MASS_KG
