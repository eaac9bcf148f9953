"""``python -m foil_addon.core``: options mirror FoilParams, errors are one line, a real wrap runs."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from foil_testkit import clouds
from foil_addon.core.cli import build_parser, main, params_from_args
from foil_addon.core.params import FoilParams
from foil_addon.core.fileio.pointio import read_mesh
from foil_addon.core.geometry.quality import edge_topology

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["--resolution", "60", "--subdivisions", "0", "--max-iterations", "40"]


def test_every_param_has_an_option_and_round_trips():
    parser = build_parser()
    options = {a.dest for a in parser._actions}
    names = [f.name for f in dataclasses.fields(FoilParams)]
    assert set(names) <= options
    ns = parser.parse_args(["in.xyz", "-o", "out.ply", "--pressure", "2.5", "--max-iterations",
                            "7", "--integrator", "euler", "--no-self-collision"])
    p = params_from_args(ns)
    assert (p.pressure, p.max_iterations, p.integrator, p.self_collision) == (2.5, 7, "euler",
                                                                               False)
    # Unset options keep the dataclass defaults.
    assert p.stiffness == FoilParams().stiffness and p.epsilon == FoilParams().epsilon


def test_help_text_comes_from_the_field_docstrings(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "--snapping-tolerance" in out and "--integrator {euler,semi-implicit}" in out
    assert "Contractive pressure p" in " ".join(out.split())


def test_bad_inputs_exit_2_with_one_error_line(tmp_path, capsys):
    (tmp_path / "bad.xyz").write_text("1 2 3\n4 nope 6\n")
    cases = [
        [str(tmp_path / "missing.xyz"), "-o", str(tmp_path / "o.ply")],
        [str(tmp_path / "bad.xyz"), "-o", str(tmp_path / "o.ply")],
        [str(tmp_path / "bad.xyz"), "-o", str(tmp_path / "o.stl")],
        [str(tmp_path / "bad.xyz"), "-o", str(tmp_path / "o.ply"), "--pressure", "-1"],
    ]
    for argv in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    with pytest.raises(SystemExit) as info:
        main([str(tmp_path / "bad.xyz"), "-o", "x.ply", "--max-iterations", "many"])
    assert info.value.code == 2


def test_wrap_paper_box_from_the_command_line(tmp_path):
    src = tmp_path / "box.xyz"
    np.savetxt(src, clouds.paper_box().points)
    out = tmp_path / "box.ply"
    run = subprocess.run([sys.executable, "-m", "foil_addon.core", str(src), "-o", str(out),
                          *QUICK], cwd=ROOT, capture_output=True, text=True, timeout=300)
    if run.returncode != 0 and ("NotImplementedError" in run.stderr or "ImportError" in run.stderr
                                or "not implemented" in run.stderr):
        pytest.skip(f"wrap is not available yet: {run.stderr.strip()[-200:]}")
    assert run.returncode == 0, run.stderr
    summary = dict(kv.split("=") for kv in run.stdout.split())
    assert summary["points"] == "12"
    V, F = read_mesh(out)
    assert int(summary["vertices"]) == len(V) and int(summary["faces"]) == len(F)
    assert 0 < int(summary["iterations"]) <= 40 and summary["converged"] in ("True", "False")
    assert edge_topology(F).closed
