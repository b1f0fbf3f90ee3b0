"""Global banded matrices of the catenary.

Component groups (each with its own Rayleigh damping, default the catenary-wide one):
``contact`` (contact wire, contact-side clamps, steady arms), ``messenger`` (messenger,
messenger-side clamps, supports) and ``dropper`` (dropper springs). Assumption: droppers are
undamped unless ``dropper_damping`` is given, so that a slack dropper carries no force at all.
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
    dropper_dofs: np.ndarray  # (n_droppers, 2): contact w DOF, messenger w DOF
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


def assemble(catenary: Catenary, mesh: Mesh, dropper_lengths: np.ndarray) -> Assembly:
    """All matrices for droppers of the given unstretched lengths (m, one per dropper along the line)."""
    n, bw = mesh.n_dof, mesh.bandwidth
    eta = catenary.tension_efficiency
    Kc, Mc, fc = _wire(mesh.x_contact, mesh.dof_contact, catenary.contact_wire, eta * catenary.contact_wire.tension, n, bw)
    Km, Mm, fm = _wire(mesh.x_messenger, mesh.dof_messenger, catenary.messenger_wire,
                       eta * catenary.messenger_wire.tension, n, bw)
    dc = mesh.dof_contact[mesh.dropper_contact_node]
    dm = mesh.dof_messenger[mesh.dropper_messenger_node]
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
    return Assembly(K_wire=Kc + Km, K=Kc_all + Km_all + Kd, M=Mc + Mm, C=C, gravity=gravity,
                    dropper_stiffness=kd, dropper_dofs=np.stack([dc, dm], axis=1),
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
