"""Global banded matrices of the catenary.

Component groups (each with its own Rayleigh damping, default the catenary-wide one):
``contact`` (contact wire, contact-side clamps, steady arms), ``messenger`` (messenger,
messenger-side clamps, supports), ``stitch`` (stitch wires) and ``dropper`` (dropper
springs). Assumption: droppers are undamped unless ``dropper_damping`` is given, so that a slack dropper carries no force at all;
``damping_droppers`` add a dashpot between the two ends of the chosen droppers.
Wire tensions are those at rest (``at_rest``) or those the droppers are designed for.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Catenary
from . import band
from .elements import GRAVITY, bending_stiffness, consistent_mass, geometric_stiffness, uniform_load
from .mesh import Mesh


@dataclass(frozen=True, kw_only=True)
class Assembly:
    K_wire: np.ndarray  # band: wire bending + tension only (static solve)
    K: np.ndarray  # band: wires, taut droppers, steady arms and supports (dynamics)
    M: np.ndarray  # band: consistent wire mass + lumped masses
    C: np.ndarray  # band: Rayleigh damping per group
    gravity: np.ndarray  # N, nodal weight loads (wires and lumped masses)
    dropper_stiffness: np.ndarray  # N/m, per dropper
    dropper_dofs: np.ndarray  # (n_droppers, 2): contact w DOF, upper w DOF (messenger or stitch wire)
    dropper_dashpot: np.ndarray  # N s/m, per dropper (0: none)
    support_dofs: np.ndarray  # (n_supports, 2): contact w DOF, messenger w DOF
    end_dofs: np.ndarray  # w DOFs fixed at the two line ends (anchors)


def _wire(mesh_x, dofs, wire, tension, n_dof, bw):
    h = np.diff(mesh_x)
    g = np.stack([dofs[:-1], dofs[:-1] + 1, dofs[1:], dofs[1:] + 1], axis=1)
    rows = np.repeat(g, 4, axis=1).ravel()
    cols = np.tile(g, (1, 4)).ravel()
    K = np.zeros((bw + 1, n_dof))
    M = np.zeros((bw + 1, n_dof))
    band.add_entries(K, rows, cols, (bending_stiffness(h, wire.bending_stiffness)
                                     + geometric_stiffness(h, tension)).ravel())
    band.add_entries(M, rows, cols, consistent_mass(h, wire.mass_per_length).ravel())
    f = np.zeros(n_dof)
    np.add.at(f, g.ravel(), uniform_load(h, -wire.mass_per_length * GRAVITY).ravel())
    return K, M, f


def _diag(n_dof, bw, dofs, values):
    A = np.zeros((bw + 1, n_dof))
    np.add.at(A[0], dofs, values)
    return A


def _dashpots(catenary: Catenary, mesh: Mesh) -> np.ndarray:
    c = np.zeros(len(mesh.dropper_x))
    dd = catenary.damping_droppers
    if dd is not None:
        count = np.bincount(mesh.dropper_span)[mesh.dropper_span]
        for i in dd.droppers:
            c[mesh.dropper_span_index == (i if i >= 0 else count + i)] = dd.coefficient
    return c


def assemble(catenary: Catenary, mesh: Mesh, dropper_lengths: np.ndarray, *, at_rest: bool = True) -> Assembly:
    """All matrices for droppers of the given unstretched lengths (m, one per dropper along the line),
    with the wire tensions at rest (else those the dropper lengths are designed for)."""
    n, bw = mesh.n_dof, mesh.bandwidth
    tension = catenary.tension_at_rest if at_rest else catenary.tension_for_design
    Kc, Mc, fc = _wire(mesh.x_contact, mesh.dof_contact, catenary.contact_wire, tension(catenary.contact_wire), n, bw)
    Km, Mm, fm = _wire(mesh.x_messenger, mesh.dof_messenger, catenary.messenger_wire,
                       tension(catenary.messenger_wire), n, bw)
    sw = catenary.stitch_wire
    Ks, Ms = np.zeros((bw + 1, n)), np.zeros((bw + 1, n))
    for x, dofs in zip(mesh.stitch_x, mesh.stitch_dofs):
        K1, M1, f1 = _wire(x, dofs, sw, tension(sw), n, bw)
        Ks += K1
        Ms += M1
        fm = fm + f1
    dc = mesh.dof_contact[mesh.dropper_contact_node]
    dm = mesh.dropper_upper_dof
    sc = mesh.dof_contact[mesh.support_contact_node]
    sm = mesh.dof_messenger[mesh.support_messenger_node]
    lengths = np.asarray(dropper_lengths, float)
    half_dropper = 0.5 * catenary.dropper_mass_per_length * lengths
    Mc += _diag(n, bw, dc, catenary.clamp_mass_contact + half_dropper)
    Mc += _diag(n, bw, sc, np.full(len(sc), catenary.steady_arm_mass))
    Mm += _diag(n, bw, dm, catenary.clamp_mass_messenger + half_dropper)
    Mm += _diag(n, bw, sm, np.full(len(sm), catenary.messenger_support_mass))
    Kc_springs = _diag(n, bw, sc, np.full(len(sc), catenary.steady_arm_stiffness))
    Km_springs = _diag(n, bw, sm, np.full(len(sm), catenary.messenger_support_stiffness))
    kd = np.array([catenary.dropper_stiffness_of(L) for L in lengths])
    Kd = np.zeros((bw + 1, n))
    band.add_entries(Kd, np.concatenate([dc, dm, dm, dc]), np.concatenate([dc, dm, dc, dm]),
                     np.concatenate([kd, kd, -kd, -kd]))
    gravity = fc + fm
    np.add.at(gravity, dc, -GRAVITY * (catenary.clamp_mass_contact + half_dropper))
    np.add.at(gravity, dm, -GRAVITY * (catenary.clamp_mass_messenger + half_dropper))
    np.add.at(gravity, sc, -GRAVITY * catenary.steady_arm_mass)
    np.add.at(gravity, sm, -GRAVITY * catenary.messenger_support_mass)
    default = catenary.damping
    dmp_c = catenary.contact_wire.damping or default
    dmp_m = catenary.messenger_wire.damping or default
    Kc_all, Km_all = Kc + Kc_springs, Km + Km_springs
    C = dmp_c.alpha * Mc + dmp_c.beta * Kc_all + dmp_m.alpha * Mm + dmp_m.beta * Km_all
    if catenary.dropper_damping is not None:
        C += catenary.dropper_damping.beta * Kd
    K_wire, M = Kc + Km, Mc + Mm
    if sw is not None:
        dmp_s = sw.damping or default
        C += dmp_s.alpha * Ms + dmp_s.beta * Ks
        K_wire, M = K_wire + Ks, M + Ms
    dash = _dashpots(catenary, mesh)
    if np.any(dash):
        band.add_entries(C, np.concatenate([dc, dm, dm, dc]), np.concatenate([dc, dm, dc, dm]),
                         np.concatenate([dash, dash, -dash, -dash]))
    return Assembly(K_wire=K_wire, K=K_wire + Kc_springs + Km_springs + Kd, M=M, C=C, gravity=gravity,
                    dropper_stiffness=kd, dropper_dofs=np.stack([dc, dm], axis=1), dropper_dashpot=dash,
                    support_dofs=np.stack([sc, sm], axis=1),
                    end_dofs=np.array([sc[0], sm[0], sc[-1], sm[-1]]))


def constrain(ab: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """A copy of ``ab`` with the rows and columns of ``dofs`` replaced by the identity."""
    out = ab.copy()
    bw, n = ab.shape[0] - 1, ab.shape[1]
    for d in dofs:
        out[:, d] = 0.0
        for k in range(1, min(bw, d) + 1):
            out[k, d - k] = 0.0
        out[0, d] = 1.0
    return out
