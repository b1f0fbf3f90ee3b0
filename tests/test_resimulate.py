"""Re-simulating a stored design runs the evaluation the study stored: ``pcopt plot force`` prints
F_m and σ equal to the stored metrics, in ``uplift = "target"`` mode too (the tuned uplift)."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from pcopt.cli import main
from pcopt.errors import PcoptError
from pcopt.evaluation import Evaluation, Status
from pcopt.standards import target_mean_force
from pcopt.store import open_store
from pcopt.study.stored import reference_evaluation, stored_study

sys.path.insert(0, str(Path(__file__).parent))
from plot_stores import target_store  # noqa: E402,F401  (session fixture)

LINE = re.compile(r"^(?P<label>.+) at (?P<speed>[\d.]+) km/h: F_m = (?P<mean>\S+) N, σ = (?P<std>\S+) N "
                  r"\(re-simulated stored evaluation\)$")


def _stored(store_path):
    with open_store(store_path, create=False) as store:
        study = stored_study(store, "target")
        reference = reference_evaluation(store, study.record)
        others = [store.get(k) for k in study.frame["key"] if k != reference.key]
    return study, reference, others


def test_target_mode_keeps_the_tuned_uplift_not_the_target(target_store):
    """The stored uplift is not F_target(v): rebuilding the models from x alone (as the figures did)
    would run another simulation than the stored one."""
    study, reference, others = _stored(target_store)
    problem = study.problem()
    assert others and all(e.status is Status.OK for e in others + [reference])
    for evaluation in (reference, *others):
        for v, tag in ((160.0, "160kmh"), (80.0, "80kmh")):
            tuned = evaluation.metrics[f"static_uplift_{tag}"]
            assert abs(tuned - target_mean_force(v)) > 0.05
            assert problem.evaluated_models(evaluation, v)[1].static_uplift == tuned
            assert problem.models(evaluation.x, v)[1].static_uplift == target_mean_force(v)


@pytest.mark.parametrize("speed, tag", [(160.0, "160kmh"), (80.0, "80kmh")])
def test_plot_force_prints_the_stored_mean_and_sigma(target_store, tmp_path, capsys, speed, tag):
    study, reference, others = _stored(target_store)
    design = others[0]
    out = tmp_path / "force.png"
    assert main(["plot", "force", str(target_store), "--design", design.key[:12], "--speed", f"{speed:g}",
                 "-o", str(out)]) == 0
    lines = [m.groupdict() for m in map(LINE.match, capsys.readouterr().out.splitlines()) if m]
    assert [(m["label"], float(m["speed"])) for m in lines] == [(f"design ({design.key[:8]})", speed),
                                                                ("benchmark", speed)]
    for printed, stored in zip(lines, (design, reference)):
        # printed to 10 significant digits; the simulator is deterministic
        assert float(printed["mean"]) == pytest.approx(stored.metrics[f"mean_{tag}"], rel=1e-9)
        assert float(printed["std"]) == pytest.approx(stored.metrics[f"std_{tag}"], rel=1e-9)
    assert out.stat().st_size > 20_000


def test_an_evaluation_without_its_tuned_uplift_cannot_be_re_simulated(target_store):
    study, _, _ = _stored(target_store)
    problem = study.problem()
    failed = problem.failed((1.01, 22000.0), "diverged")
    with pytest.raises(PcoptError, match=r"no stored static uplift at 80 km/h \(metric 'static_uplift_80kmh'\)"):
        problem.evaluated_models(failed, 80.0)


def test_variable_uplift_rebuilds_the_models_from_x_alone():
    from pcopt.problem import make_problem

    problem = make_problem("catenary_pantograph22", {"speeds_kmh": [160]})
    x = problem.reference_design()
    evaluation = Evaluation(x=x, objectives=(0.0, 0.0), constraints=(), metrics={"static_uplift_160kmh": 1.0})
    assert problem.evaluated_models(evaluation, 160.0) == problem.models(x, 160.0)
