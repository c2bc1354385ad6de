r"""Certificates (``qigraph-certificate/1``): evidence for a QI verdict that anyone can re-check.

A certificate is a JSON tree (DESIGN.md, Certificates) embedding the problem
(:meth:`qigraph.Problem.to_dict`) and the evidence, with matrices as sparse entry lists
``[[row, col, value], ...]`` over the stacked indices (row :math:`r = km + a`, column
:math:`s = jp + b`) and every value an int or an exact rational string ``"p/q"``.
:func:`qigraph.verify` re-checks one without trusting this module.

**Not QI.**  For the first violation :math:`(k, h, g, j, a, c, d, b)` of Theorem 1 found
by :func:`qigraph.check`, write :math:`r = km + a`, :math:`i = hp + c`,
:math:`l = (h-g-1)m + d`, :math:`s = jp + b`, :math:`\mathbf G = \mathbf{CB}` and
:math:`x = \mathbf G(i, l) = (C A^g B)(c, d) \ne 0` (for a time-varying plant block
:math:`(h, l)` of :math:`\mathbf{CB}`, :math:`(C_h A_{h-1} \cdots A_{l+1} B_l)(c, d)`).  With the single-entry matrices
:math:`E_1 = E_{r,i}` and :math:`E_2 = E_{l,s}`, both in :math:`\mathrm{Sparse}(\mathbf S)`
because :math:`S_{k,h}(a,c) = S_{h-g-1,j}(d,b) = 1`:

* ``witness``: :math:`\mathbf L = E_1`, :math:`\mathbf L' = E_2`, and
  :math:`\mathbf L\mathbf G\mathbf L' = x\,E_{r,s}` is nonzero at ``entry`` :math:`(r, s)`,
  where :math:`\mathbf S(r, s) = S_{k,j}(a, b) = 0`: Definition 2 fails (this is the
  necessity part of Theorem 1's proof).
* ``nonconvexity``: :math:`\mathbf L_1 = 2E_1`, :math:`\mathbf L_2 = 2E_2`.  Three entries
  of :math:`\mathbf G` vanish by causality alone, whatever the plant:
  :math:`\mathbf G(i, r)` (block :math:`(h, k)`, :math:`h \le k`),
  :math:`\mathbf G(s, l)` (block :math:`(j, h-g-1)`, :math:`j \le h-g-1`) and
  :math:`\mathbf G(s, r)` (block :math:`(j, k)`, :math:`j < k`); :math:`\mathbf G` is
  nonzero only in blocks :math:`(h', l')` with :math:`l' < h'`.  Hence
  :math:`(\mathbf G E_1)^2 = \mathbf G(i,r)\,\mathbf G E_1 = 0`, so
  :math:`Q(\mathbf L_1) = \mathbf L_1(I - \mathbf G\mathbf L_1)^{-1} = 2E_1`, likewise
  :math:`Q(\mathbf L_2) = 2E_2`, and the midpoint is :math:`\mathbf Q = E_1 + E_2`.  Then
  :math:`\mathbf Q\mathbf G\mathbf Q = E_1\mathbf G E_2 = x\,E_{r,s}` (the other three
  terms carry the vanishing entries) and
  :math:`E_{r,s}\mathbf G\mathbf Q = 0`, so the Neumann series stops after two terms:

  .. math::

      \mathbf Q(I + \mathbf G\mathbf Q)^{-1} = \mathbf Q - \mathbf Q\mathbf G\mathbf Q
      = E_1 + E_2 - x\,E_{r,s},

  which is :math:`-x \ne 0` at :math:`(r, s)`, outside :math:`\mathbf S`.  Since
  :math:`\mathbf L \mapsto Q(\mathbf L)` is a bijection with inverse
  :math:`\mathbf Q \mapsto \mathbf Q(I + \mathbf G\mathbf Q)^{-1}`, the midpoint of two
  achievable Youla parameters is not achievable: the set
  :math:`\{Q(\mathbf L) : \mathbf L \in \mathrm{Sparse}(\mathbf S)\}` is not convex
  (Proposition 1).  The construction works for every plant and every violation; no
  scaling has to be searched for.

**QI.**  The certificate records the Markov patterns :math:`\Delta_0..\Delta_{N-2}` (0/1
lists, ``(p, m)`` each) and the number of Theorem 1's block inequalities
:math:`S_{k,h}\Delta_g S_{h-g-1,j} \le S_{k,j}`, all of which hold; ``verify`` recomputes
the patterns and redoes the test.  For a time-varying plant ``markov_patterns`` lists,
for :math:`h = 1..N-1`, the row :math:`[\Delta_{h,0}, \dots, \Delta_{h,h-1}]`.

**Arithmetic.**  Only ``exact`` certificates exist.  A witness is an exact statement
about one plant; under ``structural`` arithmetic a violation may vanish for the actual
plant (a cancellation), so no exact witness need exist, and a structural QI verdict is
a statement about every plant with the graph, which recomputing one plant's Markov
parameters cannot confirm.  ``numeric`` verdicts depend on a tolerance.  Both are refused.
"""

from __future__ import annotations

import json
from pathlib import Path

from .errors import InvalidInputError
from .io import Problem
from .output import write_output
from .plant import Plant, as_plant, require_compatible
from .qi import check
from .rational import format_rational
from .report import theorem_count
from .structure import InformationStructure

__all__ = ["FORMAT", "certify", "certificate_text", "write_certificate"]

FORMAT = "qigraph-certificate/1"
"""The ``format`` string of the certificates this version writes and reads."""


def certify(plant: Plant, structure: InformationStructure, *, arithmetic: str = "exact"
            ) -> dict:
    r"""The ``qigraph-certificate/1`` tree of the QI verdict on ``structure``.

    Parameters
    ----------
    plant : Plant
    structure : InformationStructure
    arithmetic : {"exact"}
        The only arithmetic in which a certificate is a proof (see the module docstring).

    Returns
    -------
    dict
        JSON-ready: ``format``, ``problem``, ``qi``, ``arithmetic``, ``method`` (the
        checker's), and either ``violation``, ``witness``, ``nonconvexity`` (not QI) or
        ``markov_patterns``, ``inequalities`` (QI).  ``witness`` and ``nonconvexity`` also
        carry the claimed nonzero ``value`` at their ``entry``.

    Raises
    ------
    InvalidInputError
        For an arithmetic other than ``exact``, or a plant and structure that do not fit.

    Examples
    --------
    >>> import qigraph as qg
    >>> problem = qg.load("examples/not-qi-forgetting.toml")
    >>> cert = certify(problem.plant, problem.structure)
    >>> cert["qi"], cert["violation"]
    (False, {'k': 2, 'h': 2, 'g': 0, 'j': 0, 'a': 0, 'c': 1, 'd': 0, 'b': 2})
    >>> cert["witness"]
    {'L': [[4, 7, 1]], 'Lprime': [[2, 2, 1]], 'entry': [4, 2], 'value': 1}
    >>> cert["nonconvexity"]
    {'L1': [[4, 7, 2]], 'L2': [[2, 2, 2]], 'entry': [4, 2], 'value': -1}
    >>> qg.verify(cert).valid
    True
    """
    if arithmetic != "exact":
        raise InvalidInputError(
            "arithmetic", expected="exact (only an exact verdict has a certificate: a "
            "structural or numeric one is not a statement about this plant's exact Markov "
            "parameters)", found=repr(arithmetic))
    plant = as_plant(plant)
    require_compatible(plant, structure)
    report = check(plant, structure, arithmetic="exact", max_violations=1)
    tree = {"format": FORMAT, "problem": Problem(plant, structure).to_dict(),
            "qi": report.qi, "arithmetic": "exact", "method": report.method}
    N, m, p = structure.horizon, structure.inputs, structure.outputs
    if report.qi:
        patterns = plant.markov_patterns(max(N - 1, 0))
        if patterns.time_varying:  # row h - 1 lists Delta_{h,0} .. Delta_{h,h-1}
            tree["markov_patterns"] = [[patterns.block(h, l).astype(int).tolist()
                                        for l in range(h)] for h in range(1, N)]  # noqa: E741
        else:
            tree["markov_patterns"] = [pattern.astype(int).tolist() for pattern in patterns]
        tree["inequalities"] = theorem_count(N)
        return tree
    v = report.violations[0]
    r, i = v.k * m + v.a, v.h * p + v.c
    l, s = (v.h - v.g - 1) * m + v.d, v.j * p + v.b  # noqa: E741
    x = plant.markov_parameter(v.h, v.h - v.g - 1)[v.c, v.d]
    tree["violation"] = v.to_dict()
    tree["witness"] = {"L": [[r, i, 1]], "Lprime": [[l, s, 1]], "entry": [r, s],
                       "value": format_rational(x)}
    tree["nonconvexity"] = {"L1": [[r, i, 2]], "L2": [[l, s, 2]], "entry": [r, s],
                            "value": format_rational(-x)}
    return tree


def write_certificate(certificate: dict, path: str | Path) -> None:
    """Write a certificate tree as JSON (:func:`certificate_text`), atomically
    (:func:`qigraph.output.write_output`; ``-`` is standard output).

    Examples
    --------
    >>> import qigraph as qg, tempfile, os
    >>> problem = qg.load("examples/paper-example-1.toml")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "cert.json")
    ...     write_certificate(certify(problem.plant, problem.structure), path)
    ...     qg.verify(path).valid
    True
    """
    write_output(path, certificate_text(certificate), option="path")


def certificate_text(certificate: dict) -> str:
    """The JSON text of a certificate tree: one key per line at the top, compact
    matrices."""
    lines = [f"  {json.dumps(key)}: {json.dumps(value)}" for key, value in certificate.items()]
    return "{\n" + ",\n".join(lines) + "\n}\n"

