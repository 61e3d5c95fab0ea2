"""A finished run's end state carried onto another run's mesh and relaxed there
(leafshell.leaf.remesh): onto its own mesh it is the run's own end state; onto a finer mesh of
the same leaf it relaxes to the finer run's own end state; bad pairs are refused."""

import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from leafshell.errors import UserError
from leafshell.leaf.remesh import carry, carry_onto, finished_run
from leafshell.leaf.studies.paper import coarse_leaf
from leafshell.leaf.run import run_leaf

EPS0_MAX = 0.01


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("carry")
    out = {}
    for name, h_lamina in (("coarse", 3.0), ("fine", 2.0)):
        out[name] = root / name
        run_leaf(coarse_leaf(h=0.05, h_lamina=h_lamina, eps0_max=EPS0_MAX), out[name], progress=False)
    return out


def summary(run):
    return json.loads((run / "summary.json").read_text())


def test_onto_its_own_mesh_it_is_the_runs_end_state(runs):
    c = carry(runs["coarse"], runs["coarse"])
    s = summary(runs["coarse"])
    assert c.converged and c.stable and c.negative == 0
    assert c.energy == pytest.approx(s["energy"], rel=1e-10)
    assert c.mode == s["mode"] and c.kappa_x == pytest.approx(s["kappa_x"], rel=1e-6)


def test_onto_a_finer_mesh_it_relaxes_to_that_meshs_end_state(runs):
    c = carry(runs["coarse"], runs["fine"])
    fine, coarse = summary(runs["fine"]), summary(runs["coarse"])
    assert c.converged and c.stable and c.mode == fine["mode"]
    # the same equilibrium as the fine run's own path (to Newton's tolerance), not the coarse one's
    assert c.energy == pytest.approx(fine["energy"], rel=1e-8)
    assert abs(coarse["energy"] / fine["energy"] - 1) > 1e-4  # the meshes do differ


def test_a_naghdi_leaf_carried_onto_a_finer_mesh_relaxes_to_that_meshs_end_state(tmp_path):
    # the displacement's bubbles and the director angles move with the rigid alignment
    out = {}
    for name, h_lamina in (("coarse", 3.0), ("fine", 2.0)):
        out[name] = tmp_path / name
        run_leaf(coarse_leaf(h=0.05, h_lamina=h_lamina, eps0_max=EPS0_MAX, model="naghdi", error_estimate="none"),
                 out[name], progress=False)
    c = carry(out["coarse"], out["fine"])
    fine, coarse = summary(out["fine"]), summary(out["coarse"])
    assert c.converged and c.stable and c.mode == fine["mode"]
    assert c.energy == pytest.approx(fine["energy"], rel=1e-8)
    assert abs(coarse["energy"] / fine["energy"] - 1) > 1e-4


def test_unfinished_runs_and_different_strains_are_refused(runs, tmp_path):
    with pytest.raises(UserError, match="not finished"):
        carry(tmp_path, runs["coarse"])
    other = tmp_path / "short"
    shutil.copytree(runs["coarse"], other)
    s = summary(other)
    (other / "summary.json").write_text(json.dumps({**s, "eps0_final": EPS0_MAX / 2}))
    with pytest.raises(UserError, match="different eps0"):
        carry(other, runs["coarse"])
    config, _ = finished_run(runs["coarse"])
    with pytest.raises(UserError, match="another leaf .*W 12.0 against 10.0"):
        carry_onto(runs["coarse"], replace(config, W=12.0))
    with pytest.raises(UserError, match="imperfect reference"):
        carry_onto(runs["coarse"], replace(config, seed="C", seed_as="geometry", seed_amplitude=0.1))
    with pytest.raises(UserError, match="fvk leaf; only koiter and naghdi"):
        carry_onto(runs["coarse"], replace(config, model="fvk"))


@pytest.mark.mpi
@pytest.mark.parametrize("sets", [{}, {"bending": "hhj", "membrane": "blend"}, {"model": "naghdi"}],
                         ids=["koiter", "koiter-hhj", "naghdi"])
def test_the_alignment_is_a_rigid_motion_onto_the_pins(sets):
    from leafshell.leaf.remesh import _interpolated, align_to_pins
    from leafshell.leaf.scenario import build_leaf
    from leafshell.shell.transfer import collapsed
    from leafshell.solve.stability import Hessian

    leaf = build_leaf(coarse_leaf(eps0_max=EPS0_MAX, **sets))
    p, W = leaf.problem, leaf.config.W
    leaf.eps0.value = EPS0_MAX
    C, dofs = collapsed(p.q, p.model.state_layout(p.V)[0][0])  # the displacement (hhj: beside the moments)
    X, one = _interpolated(C, lambda x: x), _interpolated(C, np.ones_like)  # naghdi: a bubble's dofs at 0 in both
    node = np.isclose(one[:, 0], 1.0)
    x, y = X[:, 0] / W, X[:, 1] / W
    c, s = np.cos(0.7), np.sin(0.7)  # a bent state, turned by 0.7 rad about (1, 1, 1)/sqrt(3) and moved
    k = np.array([1.0, 1.0, 1.0]) / np.sqrt(3)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + s * K + (1 - c) * K @ K
    bent = X + W * 0.05 * np.column_stack([x * y, y**2, x**2 + np.sin(3 * y)])
    p.q.x.array[dofs] = (bent @ R.T + W * np.array([0.3, -0.2, 0.5]) * node[:, None] - X).ravel()
    if p.model.name == "naghdi":  # directors of the bent state (angles 0.2 y/W, 0.3 x/W), turned by R
        D, bd = collapsed(p.q, p.model.state_layout(p.V)[1][0])
        B = D.tabulate_dof_coordinates()
        b1, b2 = 0.2 * B[:, 1] / W, 0.3 * B[:, 0] / W
        d = np.column_stack([np.cos(b1) * np.sin(b2), -np.sin(b1), np.cos(b1) * np.cos(b2)]) @ R.T
        p.q.x.array[bd] = np.column_stack([-np.arcsin(d[:, 1]), np.arctan2(d[:, 0], d[:, 2])]).ravel()
    p.q.x.scatter_forward()
    hessian = Hessian(p)

    def energy():  # of the displacement (hhj: the moments at their optimum)
        hessian.relax_multipliers()
        return p.energy()

    e_moved = energy()
    align_to_pins(p)
    u = p.q.x.array[dofs].reshape(-1, 3)
    aligned = X + u
    # the pins hold: u = 0 at the origin vertex, u_y = u_z = 0 at the axis one, u_z = 0 at the side one
    for pin, comps in zip(p.support_points, ((0, 1, 2), (1, 2), (2,))):
        at = np.flatnonzero(node & (np.hypot(X[:, 0] - pin[0], X[:, 1] - pin[1]) < 1e-9 * W))
        assert p.comm.allreduce(len(at)) >= 1  # some rank holds the pin vertex
        values = [u[j][list(comps)] for j in at]
        assert all(np.abs(v).max() <= 1e-12 * W for v in values)
    # a rigid motion of the bent state: distances kept, the energy the same (koiter is invariant;
    # naghdi's director is turned at the nodes, and d(b) of the angles interpolated between them
    # turns only to their interpolation error: 2.6e-10 of the energy after this 0.7 rad turn)
    i, j = np.flatnonzero(node)[[0, -1]]
    assert np.linalg.norm(aligned[i] - aligned[j]) == pytest.approx(np.linalg.norm(bent[i] - bent[j]), rel=1e-12)
    assert energy() == pytest.approx(e_moved, rel=1e-10 if p.model.name != "naghdi" else 1e-8)
    # a state on its pins already stays as it is
    before = p.q.x.array.copy()
    align_to_pins(p)
    assert np.abs(p.q.x.array - before).max() <= 1e-12 * W
    hessian.destroy()

