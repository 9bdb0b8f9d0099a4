"""Bad input to every command ends in a message that names the file or option, and the
right exit code: never a traceback, never a crash.

The damaged files are made from the bundled reference recording ``reference:1`` (real
ezc3d output): cut short at several offsets, overwritten in its header, its parameter
section and its data (the offsets found from the file's own layout), edited through
ezc3d (NaN and inf markers, unknown units), or with
a rate patched to values ezc3d will not write. A damaged parameter section used to crash
or hang ezc3d itself (the process died with SIGSEGV), so the cases run as real commands
in their own processes where a crash would show; the quick ones run in this process.
"""

from __future__ import annotations

import pickle
import struct
import subprocess
import sys
from pathlib import Path

import ezc3d
import numpy as np
import pytest

from anglesim.cli import main
from anglesim.recording.trial import trial_path

SOURCE = trial_path("reference:1")
PAPER = Path(__file__).resolve().parents[2] / "src" / "anglesim" / "data" / "parameters" / "paper_table2_TM.toml"


def _layout(data: bytes) -> dict[str, int]:
    """Where a C3D file's parts are (bytes), from its header (C3D.org user guide, ch. 3)."""
    parameters = (data[0] - 1) * 512
    n_points, n_analog, first, last = struct.unpack_from("<HHHH", data, 2)
    start = (struct.unpack_from("<H", data, 16)[0] - 1) * 512
    frame = (4 * n_points + n_analog) * 4  # float data
    return {"parameters": parameters, "parameters_end": parameters + data[parameters + 2] * 512,
            "data": start, "frame": frame, "points": 16 * n_points, "frames": last - first + 1}


def _patch_rate(data: bytes, old: float, new: float) -> bytes:
    """Replace the float ``old`` stored just after a ``RATE`` parameter name by ``new``."""
    content = bytearray(data)
    at = content.find(b"RATE")
    while at >= 0:
        hit = content.find(struct.pack("<f", old), at, at + 16)
        if hit >= 0:
            content[hit:hit + 4] = struct.pack("<f", new)
        at = content.find(b"RATE", at + 1)
    return bytes(content)


@pytest.fixture(scope="module")
def bad(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("bad")
    data = SOURCE.read_bytes()
    at = _layout(data)
    data_end = at["data"] + at["frames"] * at["frame"]
    cuts = {"empty": 0, "header": 100, "parameters": (at["parameters"] + at["parameters_end"]) // 2,
            "data": (at["data"] + data_end) // 2, "end": data_end - 2 * at["frame"]}
    for name, n in cuts.items():
        (d / f"cut_{name}.c3d").write_bytes(data[:n])
    middle = at["data"] + (at["frames"] // 2) * at["frame"] + at["points"]  # a frame's force samples
    damages = {"magic": 1, "processor": at["parameters"] + 3,  # the records' lengths, types and dimensions:
               "records_a": data.index(b"LABELS", at["parameters"]), "records_b": data.index(b"RATE") - 2,
               "data": middle}
    for name, offset in damages.items():
        damaged = bytearray(data)
        damaged[offset:offset + 64] = b"\xff" * 64
        (d / f"damaged_{name}.c3d").write_bytes(bytes(damaged))

    def edited(name: str, change) -> None:  # noqa: ANN001
        c3d = ezc3d.c3d(str(SOURCE))
        change(c3d)
        c3d.write(str(d / name))

    def nan_toe(c3d) -> None:  # noqa: ANN001
        points = c3d["data"]["points"]
        points[0:3, 0, 20:26] = np.nan  # the front toe, inside the phase
        c3d["data"]["points"] = points

    def inf_frame(c3d) -> None:  # noqa: ANN001
        points = c3d["data"]["points"]
        points[0:3, :, 30] = np.inf
        c3d["data"]["points"] = points

    def furlongs(c3d) -> None:  # noqa: ANN001
        c3d["parameters"]["POINT"]["UNITS"]["value"] = ["furlongs"]

    edited("nan.c3d", nan_toe)
    edited("inf.c3d", inf_frame)
    edited("units.c3d", furlongs)
    rates = ezc3d.c3d(str(SOURCE))["parameters"]
    point_rate = float(rates["POINT"]["RATE"]["value"][0])
    analog_rate = float(rates["ANALOG"]["RATE"]["value"][0])
    (d / "analog_rate.c3d").write_bytes(_patch_rate(data, analog_rate, point_rate * 3.5))  # not a multiple
    (d / "negative_rate.c3d").write_bytes(_patch_rate(data, point_rate, -point_rate))
    (d / "text.c3d").write_text("this is not a c3d file\n")
    (d / "folder.c3d").mkdir()
    (d / "folder.toml").mkdir()
    (d / "afile").write_text("x\n")
    (d / "latin1.toml").write_bytes("[heel]\nname = \"M\xfcller\"\n".encode("latin-1"))
    (d / "malformed.toml").write_text("[heel\nvertical_stiffness = 1\n")
    paper = PAPER.read_text()
    (d / "nan.toml").write_text(paper.replace("vertical_stiffness = ", "vertical_stiffness = nan #", 1))
    (d / "negative.toml").write_text(paper.replace("vertical_stiffness = ", "vertical_stiffness = -", 1))
    (d / "unknown.toml").write_text(paper + "\n[knee]\nstiffness = 3.0\n")
    (d / "trial_values.toml").write_text(paper + '\n[trials."other_trial"]\nball_release_time = 0.12\n')
    (d / "bad_trial_value.toml").write_text(paper + f'\n[trials."{SOURCE.stem}"]\nball_release_time = inf\n')
    (d / "late_release.toml").write_text(paper + f'\n[trials."{SOURCE.stem}"]\nball_release_time = 5.0\n')
    bounds = (Path(__file__).resolve().parents[2] / "src" / "anglesim" / "data" / "bounds" / "default.toml").read_text()
    assert bounds.count("half_width = 0.005\n") == 1 and bounds.count("half_width = 0.0033\n") == 1
    (d / "wide_release.toml").write_text(bounds.replace("half_width = 0.005\n", "half_width = 5.0\n")
                                         .replace("half_width = 0.0033\n", "half_width = 5.0\n"))
    (d / "fixed_release.toml").write_text(
        bounds + f'\n[parameter."{SOURCE.stem}:ball_release_time"]\nhalf_width = 5.0\nfixed = 1.0\n')
    (d / "late_events.csv").write_text("event,time_s\nball_release,5.0\n")
    (d / "short_phase.csv").write_text("event,time_s\nfront_foot_contact,0.0233333\nball_release,0.0333333\n")
    (d / "study_late_release.toml").write_text(
        '[study]\ndetermination = ["reference:1", "reference:2"]\nevaluation = "reference:3"\nbudget = "tiny"\n'
        f'[study.trial."reference:1"]\nevents = "{d / "late_events.csv"}"\n')
    (d / "measurements.txt").write_text("hello world\nthis is not a Yeadon measurement file\n")
    (d / "study_string.toml").write_text('[study]\ndetermination = "reference:1"\nevaluation = "reference:4"\n')
    (d / "study_restarts.toml").write_text("[study]\nrestarts = 0\n")
    (d / "study_unknown.toml").write_text("[study]\nbudgett = 3\n")
    (d / "study_budget.toml").write_text("[study]\nbudget = -4\n")
    (d / "study_variant.toml").write_text('[study]\nvariants = ["XM"]\n')
    (d / "garbage.ckpt").write_bytes(b"\x80\x04garbage")
    (d / "empty.ckpt").write_bytes(b"")
    (d / "fieldless.ckpt").write_bytes(pickle.dumps({"format": "anglesim-search-checkpoint-1",
                                                     "state": {"optimiser": "annealing"}}))
    (d / "foreign.ckpt").write_bytes(pickle.dumps({"some": "dict"}))
    return d


# (command line with {d} for the folder of bad files, exit code, what the message must name)
CASES = [
    # C3D recordings: cut short, damaged, not one, absent, folders
    ("inspect {d}/cut_empty.c3d", 2, "cut_empty.c3d"),
    ("inspect {d}/cut_header.c3d", 2, "cut_header.c3d"),
    ("inspect {d}/cut_parameters.c3d", 2, "cut_parameters.c3d"),
    ("inspect {d}/cut_data.c3d", 2, "cut_data.c3d"),
    ("inspect {d}/cut_end.c3d", 2, "cut_end.c3d"),
    ("inspect {d}/damaged_magic.c3d", 2, "damaged_magic.c3d"),
    ("inspect {d}/damaged_processor.c3d", 2, "damaged_processor.c3d"),
    ("inspect {d}/damaged_records_a.c3d", 2, "damaged_records_a.c3d"),
    ("inspect {d}/damaged_records_b.c3d", 2, "damaged_records_b.c3d"),
    ("inspect {d}/damaged_data.c3d", 2, "damaged_data.c3d"),
    ("inspect {d}/text.c3d --quiet", 2, "text.c3d"),
    ("inspect {d}/absent.c3d", 2, "absent.c3d"),
    ("inspect {d}/folder.c3d", 2, "folder.c3d"),
    # NaN, inf, units and rates inside a recording
    ("inspect {d}/nan.c3d --quiet", 2, "nan.c3d"),
    ("inspect {d}/inf.c3d", 2, "inf.c3d"),
    ("inspect {d}/units.c3d", 2, "POINT:UNITS"),
    ("inspect {d}/analog_rate.c3d", 2, "ANALOG:RATE"),
    ("inspect {d}/negative_rate.c3d", 2, "negative_rate.c3d"),
    ("inspect reference:1 --events {d}/short_phase.csv", 2,
     "bowl_36.c3d: series 'point rate' is 300 Hz, too low for the phase"),
    ("simulate --trial {d}/nan.c3d --out {d}/o/nan --no-plots", 2, "nan.c3d"),
    ("simulate --trial {d}/damaged_records_a.c3d --out {d}/o/damaged --quiet", 2, "damaged_records_a.c3d"),
    ("fit {d}/cut_parameters.c3d reference:2 --budget 5 --out {d}/o/cut", 2, "cut_parameters.c3d"),
    ("evaluate {d}/damaged_processor.c3d --parameters {d}/negative.toml --out {d}/o/ev", 2,
     "damaged_processor.c3d"),
    # TOML: not UTF-8, malformed, folders, absent, NaN and absurd values, unknown names
    ("inspect reference:1 --mapping {d}/latin1.toml", 2, "latin1.toml"),
    ("inspect reference:1 --mapping {d}/malformed.toml", 2, "malformed.toml"),
    ("simulate --parameters {d}/latin1.toml --out {d}/o/s", 2, "latin1.toml"),
    ("simulate --parameters {d}/malformed.toml --out {d}/o/s", 2, "malformed.toml"),
    ("simulate --parameters {d}/nan.toml --out {d}/o/s", 2, "nan.toml"),
    ("simulate --parameters {d}/negative.toml --out {d}/o/s", 2, "toe.vertical_stiffness"),
    ("simulate --parameters {d}/unknown.toml --out {d}/o/s", 2, "knee.stiffness"),
    ("simulate --parameters {d}/folder.toml --out {d}/o/s", 2, "folder.toml"),
    ("simulate --parameters {d}/absent.toml --out {d}/o/s", 2, "absent.toml"),
    ("simulate --parameters {d}/trial_values.toml --out {d}/o/s", 2, "other_trial"),
    ("simulate --parameters {d}/bad_trial_value.toml --out {d}/o/s", 2, "ball_release_time"),
    ("simulate --model {d}/malformed.toml --out {d}/o/s", 2, "malformed.toml"),
    ("fit synthetic:1 --bounds {d}/latin1.toml --budget 5 --out {d}/o/f", 2, "latin1.toml"),
    ("fit synthetic:1 --bounds {d}/folder.toml --budget 5 --out {d}/o/f", 2, "folder.toml"),
    ("evaluate synthetic:3 --parameters {d}/folder.toml --budget 5 --out {d}/o/e", 2, "folder.toml"),
    ("evaluate synthetic:3 --parameters {d}/nan.toml --budget 5 --out {d}/o/e", 2, "nan.toml"),
    # measurement files that are not one
    ("simulate --measurements {d}/measurements.txt --out {d}/o/m", 2, "measurements.txt"),
    ("fit reference:1 --measurements {d}/measurements.txt --budget 5 --out {d}/o/m", 2, "measurements.txt"),
    ("athlete {d}/o/athlete.toml --measurements {d}/measurements.txt", 2, "measurements.txt"),
    ("athlete {d}/o/athlete.toml --measurements {d}/folder.toml", 2, "folder.toml"),
    # options out of range
    ("fit synthetic:1 --budget 0 --out {d}/o/f", 2, "--budget"),
    ("fit synthetic:1 --budget -5 --out {d}/o/f", 2, "--budget"),
    ("fit synthetic:1 --restarts 0 --out {d}/o/f", 2, "--restarts"),
    ("fit synthetic:1 --workers 0 --out {d}/o/f", 2, "--workers"),
    ("fit synthetic:1 --temperature -1 --out {d}/o/f", 2, "--temperature"),
    ("evaluate synthetic:3 --parameters x --budget -1 --out {d}/o/e", 2, "--budget"),
    ("simulate --max-step 0 --out {d}/o/s", 2, "--max-step"),
    ("simulate --output-rate -100 --out {d}/o/s", 2, "--output-rate"),
    ("simulate --release-time nan --out {d}/o/s", 2, "--release-time"),
    # release times outside the simulated phase (bowl_36: contact 0.0267 s to 0.1700 s, release 0.1367 s)
    ("simulate --release-time 5 --out {d}/o/s --no-plots", 2,
     "--release-time: ball release time 5 s is outside trial bowl_36's simulated phase, 0.0267-0.1700 s"),
    ("simulate --release-time -0.01 --out {d}/o/s --no-plots", 2, "-0.01 s is outside trial bowl_36's"),
    ("simulate --release-time 0.18 --out {d}/o/s --no-plots", 2, "after the phase ends"),
    ("simulate --parameters {d}/late_release.toml --out {d}/o/s --no-plots", 2,
     "late_release.toml: trial bowl_36's ball_release_time: ball release time 5 s is outside"),
    ("fit reference:1 --bounds {d}/wide_release.toml --budget 5 --out {d}/o/f", 2,
     "wide_release.toml: the lower bound of bowl_36:ball_release_time: ball release time -4.86333 s"),
    ("fit reference:1 --bounds {d}/fixed_release.toml --budget 5 --out {d}/o/f", 2,
     "the fixed value of bowl_36:ball_release_time: ball release time 1 s is outside"),
    ("evaluate reference:1 --parameters " + str(PAPER) + " --bounds {d}/wide_release.toml --budget 5 --out {d}/o/e",
     2, "wide_release.toml: the lower bound of bowl_36:ball_release_time"),
    ("simulate --events {d}/late_events.csv --out {d}/o/s --no-plots", 2, "late_events.csv"),
    ("study {d}/study_late_release.toml --out {d}/o/st --quiet", 2, "late_events.csv"),
    ("study --budget -3 --out {d}/o/st", 2, "--budget"),
    ("study --budget lots --out {d}/o/st", 2, "--budget"),
    ("study --restarts 0 --out {d}/o/st", 2, "--restarts"),
    ("study --trials reference:1 --out {d}/o/st", 2, "--trials"),
    ("fit synthetic:1 --budget 5 --no-checkpoint --resume --out {d}/o/f", 2, "--no-checkpoint"),
    # output folders that cannot be one
    ("simulate --out {d}/afile", 2, "afile"),
    ("simulate --out {d}/afile/below", 2, "afile/below"),
    ("fit synthetic:1 --budget 5 --out {d}/afile", 2, "afile"),
    ("evaluate synthetic:3 --parameters {d}/negative.toml --out {d}/afile/below", 2, "afile/below"),
    ("study --out {d}/afile", 2, "afile"),
    ("athlete {d}/afile/below.toml", 2, "afile/below.toml"),
    ("reference build --out {d}/afile", 2, "afile"),
    ("reference build --out {d}/o/ref --trials 0", 2, "--trials"),
    # checkpoints that cannot be resumed
    ("fit synthetic:1 --budget 5 --resume --checkpoint {d}/garbage.ckpt --out {d}/o/c", 2, "garbage.ckpt"),
    ("fit synthetic:1 --budget 5 --resume --checkpoint {d}/empty.ckpt --out {d}/o/c", 2, "empty.ckpt"),
    ("fit synthetic:1 --budget 5 --resume --checkpoint {d}/fieldless.ckpt --out {d}/o/c", 2, "fieldless.ckpt"),
    ("fit synthetic:1 --budget 5 --resume --checkpoint {d}/foreign.ckpt --out {d}/o/c", 2, "foreign.ckpt"),
    ("fit synthetic:1 --budget 5 --resume --checkpoint {d}/folder.toml --out {d}/o/c", 2, "folder.toml"),
    ("fit synthetic:1 --budget 5 --resume --out {d}/o/never", 2, "fit.ckpt"),
    ("fit synthetic:1 --budget 5 --restarts 2 --resume --out {d}/o/never2", 2, "fit.ckpt"),
    # study configurations
    ("study {d}/study_string.toml --out {d}/o/st", 2, "determination"),
    ("study {d}/study_restarts.toml --out {d}/o/st", 2, "restarts"),
    ("study {d}/study_unknown.toml --out {d}/o/st", 2, "budgett"),
    ("study {d}/study_budget.toml --out {d}/o/st", 2, "study_budget.toml"),
    ("study {d}/study_variant.toml --out {d}/o/st", 2, "XM"),
    ("study {d}/latin1.toml --out {d}/o/st", 2, "latin1.toml"),
    ("study {d}/malformed.toml --out {d}/o/st", 2, "malformed.toml"),
    ("study {d}/absent.toml --out {d}/o/st", 2, "absent.toml"),
    ("study {d}/folder.toml --out {d}/o/st", 2, "folder.toml"),
]
# Cases where the recording library itself used to crash: run as real processes.
IN_A_PROCESS = {i for i, (line, _, _) in enumerate(CASES) if "damaged" in line}


def test_there_are_enough_cases_across_every_command():
    commands = {line.split()[0] for line, _, _ in CASES}
    assert len(CASES) >= 40 and commands == {"inspect", "simulate", "fit", "evaluate", "study", "athlete", "reference"}


@pytest.mark.parametrize("index", range(len(CASES)), ids=[c[0].replace("{d}/", "") for c in CASES])
def test_bad_input_is_named_with_the_right_exit_code(bad, index, capsys):
    line, expected, named = CASES[index]
    argv = line.format(d=bad).split()
    if index in IN_A_PROCESS:
        run = subprocess.run([sys.executable, "-m", "anglesim", *argv], capture_output=True, text=True, timeout=120)
        code, out, err = run.returncode, run.stdout, run.stderr
    else:
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own refusals (exit 2, naming the option)
            code = exc.code
        out, err = capsys.readouterr()
    assert code == expected, err
    assert "Traceback" not in out + err
    assert named in err, err  # on stderr: with --quiet too
    assert f"anglesim {' '.join(argv[:2]) if argv[0] == 'reference' else argv[0]}" in err  # which command refused it
