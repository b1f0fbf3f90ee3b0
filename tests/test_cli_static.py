"""pcopt static: heights at the droppers and dropper tensions of the static shape."""
import json

from pcopt.cli import main


def test_static_json_reports_every_dropper(capsys):
    assert main(["static", "--catenary", "en50318-2002", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["dropper_x"]) == len(out["dropper_tension_n"]) == 90
    assert max(abs(h) for h in out["contact_height_mm"]) < 1e-6  # the 2002 case has no pre-sag
    assert out["n_slack"] == 0 and min(out["dropper_tension_n"]) > 0


def test_static_table_marks_slack_droppers(tmp_path, capsys):
    model = tmp_path / "long_dropper.toml"
    model.write_text('[catenary]\nbase = "benchmark"\n'
                     'dropper_lengths = [1.017, 0.896, 0.810, 0.758, 0.80, 0.758, 0.810, 0.896, 1.017]\n')
    assert main(["static", str(model)]) == 0
    out = capsys.readouterr().out
    assert "slack" in out.splitlines()[6]  # the mid-span dropper of the reported span
    assert "slack droppers at rest: 10 of 90" in out


def test_static_span_out_of_range_names_the_option(capsys):
    assert main(["static", "--span", "0"]) == 2
    assert "--span" in capsys.readouterr().err
