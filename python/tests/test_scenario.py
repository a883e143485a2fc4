"""Loading worlds and running them whole from Python: the paper's numbers,
the CLI's trajectory hash and files, and located errors for bad worlds."""

import json

import pytest

import dronesim
from conftest import WORLDS, run_cli, world


def test_octahedron_gamma_decays_at_twice_the_gain():
    # Fig. 1-3 world, single integrator, K = 1: gamma decays as exp(-2Kt)
    # (Aranda et al., eq. 12), so the fitted rate is 2K = 2.0.
    s = dronesim.Scenario.from_file(world("octahedron.ron"))
    assert (s.name, s.robot_count, s.dynamics) == ("octahedron", 6, "integrator")
    summary = s.run()
    assert summary["outcome"] == "completed"
    assert summary["fitted_gamma_rate"] == pytest.approx(2.0, rel=1e-3)
    assert summary["theoretical_gamma_rate"] == pytest.approx(2.0, rel=1e-12)
    assert summary["time_to_converge"] < 7.0
    assert all(v["passed"] for v in summary["expectations"])


def test_run_gives_the_cli_summary_and_files(cli, tmp_path):
    path = world("octahedron.ron")
    done = run_cli(cli, path, tmp_path / "cli")
    assert done.returncode == 0, done.stderr
    py_summary = dronesim.Scenario.from_file(path).run(out=str(tmp_path / "py"))
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert py_summary == cli_summary
    for name in sorted(p.name for p in (tmp_path / "cli").iterdir()):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_a_parse_error_is_located_with_help():
    text = (WORLDS / "octahedron.ron").read_text().replace("dt: 0.001,", "dt: 0.001", 1)
    with pytest.raises(dronesim.InputError) as e:
        dronesim.Scenario.from_str(text, path="bad.ron")
    assert isinstance(e.value, ValueError)
    assert e.value.file == "bad.ron"
    assert (e.value.line, e.value.col) != (None, None)
    assert str(e.value).startswith(f"bad.ron:{e.value.line}:{e.value.col}: ")


def test_a_bad_value_is_located_at_its_field_with_help():
    source = (WORLDS / "octahedron.ron").read_text()
    text = source.replace("gain: 1.0", "gain: -1.0", 1)
    with pytest.raises(dronesim.InputError) as e:
        dronesim.Scenario.from_str(text, path="neg.ron")
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "gain: -1.0" in l)
    assert e.value.line == line
    assert "\n  help: " in str(e.value)
    assert e.value.hint


def test_a_missing_file_names_it():
    with pytest.raises(dronesim.InputError) as e:
        dronesim.Scenario.from_file("no/such/world.ron")
    assert "no/such/world.ron" in str(e.value)
    assert "help:" in str(e.value)


def test_reseeding_redraws_random_starts_only():
    text = """(
        name: "rand", duration: 0.1, dt: 0.01, formation: Octahedron(radius: 1.0),
        target: Static((0.0, 0.0, 0.0)),
        robots: Random(count: 6, seed: 1, center: (0.0, 0.0, 0.0), half_extent: (3.0, 3.0, 3.0)),
    )"""
    s = dronesim.Scenario.from_str(text)
    assert (s.with_seed(1).starts() == s.starts()).all()
    assert not (s.with_seed(2).starts() == s.starts()).all()
    assert (s.with_seed(2).starts() == s.with_seed(2).starts()).all()
    fixed = dronesim.Scenario.from_file(world("octahedron.ron"))
    assert (fixed.with_seed(5).starts() == fixed.starts()).all()
