"""Real lines (issue 10): span-by-span lines, per-wire tensioning efficiency, stitch wires,
damping droppers, contact-wire irregularity. Static checks only (fast); one short simulation."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcopt.errors import InputError
from pcopt.fem.mesh import build_mesh
from pcopt.model import Catenary, Span, Wire, builtin_catenary
from pcopt.model.toml_io import dump, loads
from pcopt.simulator import static_shape


def _mid_span_height(catenary: Catenary) -> float:
    shape = static_shape(catenary)
    span = catenary.n_spans // 2
    x_mid = 0.5 * (catenary.support_positions[span] + catenary.support_positions[span + 1])
    return float(np.interp(x_mid, shape.x_contact, shape.z_contact))


def _as_spans(catenary: Catenary, **changes) -> Catenary:
    span = Span(length=catenary.span_length, dropper_positions=catenary.dropper_positions,
                dropper_lengths=catenary.dropper_lengths, presag=catenary.presag)
    return dataclasses.replace(catenary, spans=(span,) * catenary.n_spans, span_length=None, n_spans=None,
                               dropper_positions=None, dropper_lengths=None, presag=None, **changes)


def _with_eta(catenary: Catenary, wire: str, eta: float) -> Catenary:
    return dataclasses.replace(catenary, **{wire: dataclasses.replace(getattr(catenary, wire), tension_efficiency=eta)})


# --- span-by-span lines ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["benchmark", "en50318-2002"])
def test_listed_equal_spans_give_the_repeated_span_result(name):
    repeated = builtin_catenary(name)
    listed = _as_spans(repeated)
    assert listed.n_spans == repeated.n_spans and listed.span_length == repeated.span_length
    a, b = static_shape(repeated), static_shape(listed)
    np.testing.assert_allclose(b.z_contact, a.z_contact, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.dropper_lengths, a.dropper_lengths, rtol=0, atol=1e-12)


def test_unequal_spans_and_support_heights_meet_the_designed_heights():
    base = builtin_catenary("en50318-2002")
    spans = tuple(Span(length=L, dropper_positions=tuple(np.linspace(4.0, L - 4.0, 7)), presag=(0.0, 0.02, 0.03, 0.04, 0.03, 0.02, 0.0))
                  for L in (60.0, 50.0, 55.0, 60.0, 45.0, 60.0))
    heights = (0.0, 0.0, 0.05, 0.10, 0.05, 0.0, 0.0)
    line = dataclasses.replace(base, spans=spans, span_length=None, n_spans=None, dropper_positions=None, presag=None,
                               support_heights=heights)
    assert line.support_positions == pytest.approx((0, 60, 110, 165, 225, 270, 330))
    shape = static_shape(line)
    mesh = build_mesh(line, 0.5, 1.0)
    k, x = mesh.dropper_span, mesh.dropper_x
    xs, h = np.asarray(line.support_positions), np.asarray(heights)
    presag = np.concatenate([s.presag for s in spans])
    target = h[k] + (h[k + 1] - h[k]) * (x - xs[k]) / (xs[k + 1] - xs[k]) - presag
    np.testing.assert_allclose(shape.contact_height_at_droppers, target, atol=2e-4)  # dropper stretch under load
    np.testing.assert_allclose(np.interp(xs, shape.x_contact, shape.z_contact), h, atol=1e-12)
    assert shape.n_slack == 0


def test_spans_must_agree_on_lengths_or_presag():
    base = builtin_catenary("benchmark")
    a = Span(length=55.0, dropper_positions=base.dropper_positions, dropper_lengths=base.dropper_lengths)
    b = Span(length=55.0, dropper_positions=base.dropper_positions, presag=(0.0,) * 9)
    with pytest.raises(InputError) as exc:
        dataclasses.replace(base, spans=(a, b), span_length=None, n_spans=None, dropper_positions=None,
                            dropper_lengths=None)
    assert exc.value.field == "spans"


def test_span_errors_name_the_span_and_field():
    text = dump(catenary=_as_spans(builtin_catenary("benchmark")))
    text = text.replace("length = 55.0", "length = 55.0", 1).replace("dropper_positions = [4.5,", "dropper_positions = [-4.5,", 1)
    with pytest.raises(InputError) as exc:
        loads(text, source="line.toml")
    assert exc.value.source == "line.toml"
    assert exc.value.field == "catenary.spans[0].dropper_positions[0]"


def test_spans_round_trip_and_replace_the_base_repeated_span():
    listed = _as_spans(builtin_catenary("benchmark"), support_heights=(0.0,) * 5 + (0.02,) + (0.0,) * 5)
    assert loads(dump(catenary=listed)).catenary == listed
    text = "[catenary]\nbase = 'benchmark'\n" + "".join(
        f"[[catenary.spans]]\nlength = {L}\ndropper_positions = [10.0, 20.0, 30.0]\npresag = [0.0, 0.01, 0.0]\n"
        for L in (40.0, 45.0, 40.0))
    line = loads(text).catenary
    assert line.n_spans == 3 and line.span_length == pytest.approx(125.0 / 3) and line.dropper_positions is None
    assert static_shape(line).n_slack == 0


# --- tensioning efficiency per wire ---------------------------------------------------------------

def test_messenger_efficiency_dominates_the_contact_wire_height():
    base = builtin_catenary("benchmark")
    mw = _mid_span_height(_with_eta(base, "messenger_wire", 1.05)) - _mid_span_height(_with_eta(base, "messenger_wire", 0.95))
    cw = _mid_span_height(_with_eta(base, "contact_wire", 1.05)) - _mid_span_height(_with_eta(base, "contact_wire", 0.95))
    assert mw >= 0.01  # a taut messenger lifts the whole span (physics.md 5: up to +-3 cm)
    assert 0 < cw < mw


def test_dropper_lengths_stay_those_designed_at_unit_efficiency():
    base = builtin_catenary("en50318-2002")  # lengths designed from the pre-sag
    lossy = _with_eta(_with_eta(base, "messenger_wire", 0.95), "contact_wire", 1.03)
    a, b = static_shape(base), static_shape(lossy)
    np.testing.assert_array_equal(b.dropper_lengths, a.dropper_lengths)
    assert np.max(np.abs(b.z_contact - a.z_contact)) > 1e-3


def test_efficiency_scales_the_tension_at_rest_and_the_wave_speed():
    base = dataclasses.replace(builtin_catenary("benchmark"), tension_efficiency=0.98)
    line = _with_eta(base, "contact_wire", 1.04)
    assert line.tension_at_rest(line.contact_wire) == pytest.approx(0.98 * 1.04 * 22e3)
    assert line.tension_for_design(line.contact_wire) == pytest.approx(0.98 * 22e3)
    assert line.wave_speed() == pytest.approx(np.sqrt(0.98 * 1.04 * 22e3 / 1.35))


@pytest.mark.parametrize("eta", [0.89, 1.11, float("nan")])
def test_efficiency_out_of_range_is_one_clear_error(eta):
    with pytest.raises(InputError) as exc:
        Wire(mass_per_length=1.0, tension=1e4, bending_stiffness=0.0, tension_efficiency=eta)
    assert exc.value.field == "tension_efficiency" and "[0.9, 1.1]" in exc.value.reason
    text = f"[catenary]\nbase = 'benchmark'\n[catenary.messenger_wire]\ntension_efficiency = {eta if eta == eta else 'nan'}\n"
    with pytest.raises(InputError) as exc:
        loads(text, source="eta.toml")
    assert str(exc.value).startswith("eta.toml: catenary.messenger_wire.tension_efficiency: must be within [0.9, 1.1]")
