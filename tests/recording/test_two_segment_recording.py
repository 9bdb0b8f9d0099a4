"""The recording side follows the model file (issue 19, item 1): on the two-segment trunk
the angles, the massless segments (the hips' relative to the pelvis), the thorax's driven
length, the root's orientation, the scored trunk line and the mass centre are those the
engine's own link system has, when the recording is made of it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.description import load_model
from anglesim.recording.inertia import model_mass_centre
from anglesim.recording.plane import DEFAULT_MIN_SEPARATION_M, Layout, drive_channels, scored_trunk_orientation, trunk_orientation
from anglesim.recording.trunk import TWO_SEGMENT_TRUNK
from anglesim.simulation.kinematics import shape
from anglesim.study.mechanism import mass_centre
from anglesim.simulation.synthetic import synthetic_drive

THETA = math.radians(100.0)  # the root's (thorax's) orientation; any would do


def _landmarks(model, sh, layout: Layout) -> dict[str, np.ndarray]:
    """Every landmark of the layout where the engine's TM link system puts it, in the plane
    (root origin at 1 m, 1 m; the root at THETA)."""
    c, s = math.cos(THETA), math.sin(THETA)

    def place(v: np.ndarray) -> np.ndarray:
        return np.array([1.0, 1.0]) + np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], -1)

    points: dict[str, np.ndarray] = {}
    for name, (proximal, distal) in layout.segments.items():
        seg = model.segments[name]
        far = max(seg.points.values(), key=lambda p: p[0]) if seg.points else (seg.length_m, 0.0)
        end = next(p for p, xy in seg.points.items() if xy == far) if seg.points else None
        points.setdefault(proximal, place(sh.origins[name][0]))
        if end is not None and abs(far[1]) < 1e-12 and abs(far[0] - seg.length_m) < 1e-9:
            points.setdefault(distal, place(sh.segment_points[name][end][0]))
    child = {j.at: j.child for j in model.joints}
    for m, (first, second) in layout.massless.items():
        ends = model.massless_segments[[x.name for x in model.massless_segments].index(m)].ends
        points[first] = place(sh.origins[child[f"{m}.{ends[0]}"]][0])
        points[second] = place(sh.origins[child[f"{m}.{ends[1]}"]][0])
    return points, place


@pytest.fixture(scope="module")
def made():
    model = load_model(TWO_SEGMENT_TRUNK)
    drive = synthetic_drive(model)
    t = np.linspace(0.0, 0.15, 31)
    sh = shape(model, "TM", drive, t)
    layout = Layout.from_model(model)
    points, place = _landmarks(model, sh, layout)
    return model, drive, t, sh, layout, points, place


def test_every_channel_is_recovered(made):
    """The recording's drive channels of the link system's landmarks are its drive's (to
    rounding; angles modulo whole turns): the lumbar angle, the limbs hanging from the pelvis,
    the hips' orientation relative to the pelvis, the thorax's length."""
    model, drive, t, sh, layout, points, _ = made
    truth = drive.evaluate(t)
    channels = drive_channels(points, layout)
    assert set(model.drive_channels("TM")) <= set(channels)
    for name in model.drive_channels("TM"):
        got, want = channels[name], truth[name][0]
        if name.startswith(("angle:", "orientation:")):
            got = np.angle(np.exp(1j * (got - want)))
            want = np.zeros_like(want)
        if name.startswith("orientation:"):
            # where the projected separation is under the trusted one its direction is
            # interpolated (plane.massless_segments): compare where it is trusted
            trusted = np.abs(truth[f"length:{name.split(':')[1]}"][0]) >= DEFAULT_MIN_SEPARATION_M
            assert trusted.sum() > 20
            got, want = got[trusted], want[trusted]
        np.testing.assert_allclose(got, want, atol=1e-9, err_msg=name)


def test_root_orientation_trunk_line_and_mass_centre(made):
    """The root's orientation is the thorax's (the free coordinate's initial value), F3's
    target the mid-hip -> head-top line, and the landmark mass centre the model's."""
    model, _, _, sh, layout, points, place = made
    root = trunk_orientation(points, layout)
    np.testing.assert_allclose(np.angle(np.exp(1j * (root - THETA))), 0.0, atol=1e-12)
    line = scored_trunk_orientation(points, layout)
    np.testing.assert_allclose(np.angle(np.exp(1j * (line - THETA - sh.trunk_line_angle))), 0.0, atol=1e-12)
    assert np.ptp(line - root) > math.radians(1.0)  # the two differ: the spine bends
    com = model_mass_centre(model, layout, points)
    np.testing.assert_allclose(com, place(mass_centre(model, sh)), atol=1e-9)

