"""The appendix's stacked matrices against a direct simulation of the plant, exactly; the
maps Q <-> L and v <-> g against the closed loop simulated step by step."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import qigraph as qg
from qigraph.synthesis import Control, Disturbance, Stacked, closed_loop, maps

from .strategies import examples, plants

VALUES = st.sampled_from([0, 1, -1, 2, Fraction(1, 2), Fraction(-3, 2)])


def vector(draw, size):
    return np.array(draw(st.lists(VALUES, min_size=size, max_size=size)), dtype=object)


def matrix(draw, rows, cols):
    return vector(draw, rows * cols).reshape(rows, cols)


@st.composite
def setups(draw):
    plant = draw(plants())
    N = draw(st.integers(1, 4))
    s, r = draw(st.integers(1, 3)), draw(st.integers(0, 2))
    n, m = plant.n, plant.m
    control = Control(x0=vector(draw, n), U=matrix(draw, s, n), V=matrix(draw, s, m),
                      b=vector(draw, s), R=matrix(draw, r, n) if r else None,
                      z=vector(draw, r) if r else None, disturbance=Disturbance.box(1))
    u = [vector(draw, m) for _ in range(N)]
    w = [vector(draw, plant.nw) for _ in range(N)]
    return plant, control, N, u, w


def simulate(plant, x0, u, w):
    """x_{k+1} = A x_k + B u_k + D w_k and y_k = C x_k + H w_k, exactly."""
    xs, ys = [x0], []
    for uk, wk in zip(u, w, strict=True):
        ys.append(plant.C.dot(xs[-1]) + plant.H.dot(wk))
        xs.append(plant.A.dot(xs[-1]) + plant.B.dot(uk) + plant.D.dot(wk))
    ys.append(plant.C.dot(xs[-1]))  # y_N, with w_N = 0
    return xs, ys


@settings(max_examples=examples(40))
@given(setups())
def test_stacked_matrices_reproduce_the_plant_and_the_constraints(setup):
    plant, control, N, u, w = setup
    st_ = Stacked(plant, control, horizon=N)
    xs, ys = simulate(plant, control.x0, u, w)
    ub = np.concatenate(u + [np.zeros(plant.m, dtype=object)])
    wb = np.concatenate(w + [np.zeros(plant.nw, dtype=object)])
    x = st_.A.dot(control.x0) + st_.B.dot(ub) + st_.E_D.dot(wb)
    assert (x == np.concatenate(xs)).all()
    assert (st_.C.dot(x) + st_.H.dot(wb) == np.concatenate(ys)).all()
    # y = CA x0 + CB u + P w
    assert (st_.CA + st_.CB.dot(ub) + st_.P.dot(wb) == np.concatenate(ys)).all()
    assert (st_.CB == plant.stacked_cb(N)).all()
    # F u + G w - c stacks U x_k + V u_k - b (k < N) and R x_N - z
    rows = [control.U.dot(xs[k]) + control.V.dot(u[k]) - control.b for k in range(N)]
    rows.append(control.R.dot(xs[N]) - control.z)
    assert (st_.F.dot(ub) + st_.G.dot(wb) - st_.c == np.concatenate(rows)).all()
    assert st_.rows == N * control.s + control.r


@st.composite
def feedbacks(draw):
    case_plant = draw(plants())
    N = draw(st.integers(1, 4))
    m, p = case_plant.m, case_plant.p
    S = np.zeros((m * (N + 1), p * (N + 1)), dtype=bool)
    for k in range(N):
        for j in range(k + 1):
            S[k * m:(k + 1) * m, j * p:(j + 1) * p] = matrix(draw, m, p) != 0
    structure = qg.InformationStructure.from_stacked(S, horizon=N, inputs=m, outputs=p)
    L = np.where(S, matrix(draw, *S.shape), 0).astype(object)
    g = np.concatenate([vector(draw, m) for _ in range(N)] + [np.zeros(m, dtype=object)])
    control = Control(x0=vector(draw, case_plant.n), U=np.zeros((1, case_plant.n), int),
                      V=np.zeros((1, m), int), b=[0], disturbance=Disturbance.box(1))
    w = np.array([[float(x) for x in vector(draw, case_plant.nw)] for _ in range(N)])
    return case_plant, structure, control, L, g, w


@settings(max_examples=examples(40))
@given(feedbacks())
def test_maps_between_output_and_disturbance_feedback_agree_with_the_closed_loop(case):
    plant, structure, control, L, g, w = case
    N = structure.horizon
    st_ = Stacked(plant, control, horizon=N)
    Q = maps.l_to_q(L, st_.CB)
    v = maps.g_to_v(g, Q=Q, CB=st_.CB, CA=st_.CA)
    # exact round trip
    L_back = maps.q_to_l(Q, st_.CB)
    assert (L_back == L).all()
    assert (maps.v_to_g(v, L=L_back, CB=st_.CB, CA=st_.CA) == g).all()
    # Q is causal (block lower triangular, zero last block row and column)
    blocks = Q.reshape(N + 1, plant.m, N + 1, plant.p)
    assert all(not blocks[k, :, j].any() for k in range(N + 1) for j in range(N + 1)
               if j > k or k == N or j == N)
    # u = Q P w + v, against u = L y + g simulated step by step (floats)
    u = closed_loop(plant, control, L=L.astype(float), g=g.astype(float), w=w[None]).u
    wb = np.concatenate([w.ravel(), np.zeros(plant.nw)])
    expected = (Q.astype(float) @ st_.numeric("P") @ wb + v.astype(float))[:plant.m * N]
    scale = 1 + np.abs(expected).max()
    assert np.abs(u[0].ravel() - expected).max() <= 1e-9 * scale
