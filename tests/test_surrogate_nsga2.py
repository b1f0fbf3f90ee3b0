"""The surrogate-assisted NSGA-II: its screening rule, refit schedule, training data and that
screening pays at equal budgets (the common contract is in tests/test_drivers.py)."""
from __future__ import annotations

import numpy as np
import pytest
from pymoo.indicators.hv import HV

import pcopt.solvers.surrogate_nsga2 as surrogate_module
from pcopt.driver import make_driver
from pcopt.errors import InputError
from pcopt.evaluator import Evaluator
from pcopt.problem import make_problem
from pcopt.solvers._screening import aggregate, choose, constraint_scales, survival_order
from pcopt.store import MemoryStore


def run(driver, evaluator, fail=None):
    asked = []
    while not driver.done:
        designs = driver.ask()
        evaluations = evaluator.evaluate_batch(designs)
        if fail is not None:
            evaluations = [driver.problem.failed(e.x, "diverged") if fail(e.x) else e for e in evaluations]
        driver.tell(designs, evaluations)
        asked.append(designs)
    return asked


def hypervolume(problem, name, seed, budget, reference, settings):
    evaluator = Evaluator(problem, MemoryStore())
    driver = make_driver(name, problem, {"seed": seed, "max_evaluations": budget, **settings})
    evaluations = evaluator.evaluate_batch(np.vstack(run(driver, evaluator)))
    F = np.array([e.objectives for e in evaluations if e.feasible])
    return HV(ref_point=np.asarray(reference))(F)


@pytest.mark.parametrize("problem_name, settings, reference", [("bnh", {}, (140.0, 50.0)),
                                                               ("zdt1", {"n_var": 6}, (1.1, 1.1))])
def test_screening_beats_plain_nsga2_at_equal_budget(problem_name, settings, reference):
    """100 evaluations, the benchmark settings (population 20; 10 of 500 screened offspring
    simulated per generation): a larger hypervolume than NSGA-II for each of seeds 0-2."""
    problem = make_problem(problem_name, settings)
    for seed in (0, 1, 2):
        plain = hypervolume(problem, "nsga2", seed, 100, reference, {"pop_size": 20, "n_gen": 5})
        screened = hypervolume(problem, "surrogate_nsga2", seed, 100, reference,
                               {"pop_size": 20, "n_offsprings": 10, "n_gen": 9})
        assert screened > plain, (seed, screened, plain)


def test_choose_ranks_predicted_fronts_feasible_first():
    F_pop, v_pop = np.array([[1.0, 1.0]]), np.zeros(1)
    F_cand = np.array([[2.0, 2.0], [0.4, 0.6], [0.5, 0.5], [3.0, 3.0]])
    v_cand = np.array([0.0, 0.3, 0.0, 0.1])  # the second would dominate, but is predicted infeasible
    assert choose(F_pop, v_pop, F_cand, v_cand, 1) == [2]
    assert choose(F_pop, v_pop, F_cand, v_cand, 2) == [2, 0]
    assert choose(F_pop, v_pop, F_cand, v_cand, 4) == [2, 0, 3, 1]  # infeasible ones by violation
    rank, crowding = survival_order(np.vstack([F_pop, F_cand]), np.concatenate([v_pop, v_cand]))
    assert list(rank) == [1, 2, 4, 0, 3] and crowding[[2, 4]].tolist() == [0, 0]  # fronts, then violations 0.1, 0.3


def test_aggregated_constraint_uses_only_violated_constraints_in_their_spread():
    G = np.array([[-1.0, -5.0, 2.0], [-2.0, -6.0, -2.0], [-3.0, 4.0, 0.0]])
    scales = constraint_scales(G)
    assert scales[0] == 0.0 and scales[1] == pytest.approx(np.std(G[:, 1])) and scales[2] == pytest.approx(np.std(G[:, 2]))
    c = aggregate(G, scales)
    assert np.all((c <= 0) == np.all(G <= 0, axis=1))
    assert aggregate(G[:, :1], scales[:1]) is None


def test_each_generation_simulates_the_best_share_of_its_candidates(monkeypatch):
    problem = make_problem("bnh")
    pools = []

    def spy(F_pop, v_pop, F_cand, v_cand, n):
        pools.append((len(F_pop), len(F_cand), n))
        return choose(F_pop, v_pop, F_cand, v_cand, n)

    monkeypatch.setattr(surrogate_module, "choose", spy)
    driver = make_driver("surrogate_nsga2", problem, {"pop_size": 8, "n_offsprings": 4, "candidates": 5, "n_gen": 4})
    sizes = [len(b) for b in run(driver, Evaluator(problem, MemoryStore()))]
    assert sizes == [8, 4, 4, 4]
    assert pools == [(8, 20, 4)] * 3  # 5 x 4 candidates scored against the population of 8, 4 simulated


def test_hyperparameters_are_refitted_as_the_data_grows():
    """refit_growth 0.5, 6 designs then 3 per generation: fits at 6, 9 (>= 1.5 x 6), 15 (>= 13.5)
    and 24 (>= 22.5) designs; in between the GPs keep their hyperparameters."""
    problem = make_problem("zdt1", {"n_var": 3})
    driver = make_driver("surrogate_nsga2", problem, {"pop_size": 6, "n_offsprings": 3, "n_gen": 8,
                                                      "refit_growth": 0.5, "gp_max_iter": 20})
    evaluator = Evaluator(problem, MemoryStore())
    fitted_at, thetas = [], []
    while not driver.done:
        designs = driver.ask()
        if driver.generations_told:
            fitted_at.append(driver.fitted_at)
            thetas.append(driver.thetas)
        driver.tell(designs, evaluator.evaluate_batch(designs))
    assert fitted_at == [6, 9, 9, 15, 15, 15, 24]
    assert thetas[1] == thetas[2] and thetas[3] == thetas[5] and thetas[2] != thetas[3]


def test_failed_evaluations_stay_out_of_the_training_data():
    problem = make_problem("bnh")
    driver = make_driver("surrogate_nsga2", problem, {"pop_size": 8, "n_offsprings": 4, "n_gen": 4, "seed": 1})
    asked = np.vstack(run(driver, Evaluator(problem, MemoryStore()), fail=lambda x: x[0] > 2.5))
    ok = int(np.sum(asked[:, 0] <= 2.5))
    assert 0 < ok < len(asked) and len(driver.data["u"]) == ok and np.isfinite(driver.data["F"]).all()
    assert len(driver.seen) == len(asked)  # failed designs are never asked again either


def test_warm_start_joins_the_training_data():
    problem = make_problem("bnh")
    evaluator = Evaluator(problem, MemoryStore())
    earlier = np.vstack(run(make_driver("nsga2", problem, {"pop_size": 8, "n_gen": 2, "seed": 0}), evaluator))
    stored = evaluator.evaluate_batch(earlier)
    driver = make_driver("surrogate_nsga2", problem, {"pop_size": 6, "n_offsprings": 3, "n_gen": 3, "seed": 0})
    driver.warm_start(stored)
    assert len(driver.data["u"]) == 16
    asked = np.vstack(run(driver, evaluator))
    assert len(driver.data["u"]) == 16 + len(asked) and not {problem.snap(x) for x in asked[6:]} & {e.x for e in stored}


def test_options_are_validated_at_once():
    problem = make_problem("bnh")
    with pytest.raises(InputError, match=r"driver\.candidates: must be >= 1"):
        make_driver("surrogate_nsga2", problem, {"candidates": 0})
    with pytest.raises(InputError, match=r"driver\.kappa: must be float"):
        make_driver("surrogate_nsga2", problem, {"kappa": "high"})
