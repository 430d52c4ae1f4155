"""Wrench data as a robot measures them (cas_plugin.numeric.wrench_data, via simulate_path).

A force-torque model's path is a pose path with, at each point, ``w = sum_i lambda_i W_i`` for
random ``lambda_i >= 0``.  The expected wrenches are recomputed here from the model files'
``wrenches:`` text with plain NumPy (``W = (n, c x n)``, planar ``(n_x, n_y, c_x n_y - c_y n_x)``,
the convention of cas_plugin/geometry/wrench.py's docstring), never with the code under test.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
import sympy
import yaml

from cas_plugin.base.keys import model_hash
from cas_plugin.engine.results import Distinguishability
from cas_plugin.errors import ComputationError
from cas_plugin.geometry.wrench import force_torque
from cas_plugin.model.contact_model import load_model, model_from_mapping
from cas_plugin.numeric.crosscheck import crosscheck
from cas_plugin.numeric.distinguishability import fit_evidence
from cas_plugin.numeric.identifiability import identifiability_evidence
from cas_plugin.numeric.simulation import sample_parameters, share_paths, simulate_path
from cas_plugin.numeric.symbolic import open_base

PLANAR, SPATIAL = "2d-vertex-edge-env1t-obj0t-ft", "3d-face-face-envk-obj3t-ft"


def _file(repo_root, name):
    return yaml.safe_load((repo_root / "library" / "principal_contacts" / f"{name}.yaml").read_text())


def _numpy(data, texts):
    """NumPy functions of (parameters, sensors) for expression texts of a model file."""
    names = data["parameters"] + data["sensors"]
    symbols = {n: sympy.Symbol(n) for n in names}  # beta, gamma: symbols, not sympy functions
    exprs = [sympy.sympify(str(t), locals=symbols) for t in texts]
    fn = sympy.lambdify([symbols[n] for n in names], exprs, modules="numpy")
    return lambda p, s: np.array([np.broadcast_to(v, s[0].shape)
                                  for v in fn(*p, *s)], dtype=float)


def _p_hat(model, seed=0):
    return {k: float(v) for k, v in sample_parameters(model, seed).items()}


@pytest.mark.parametrize("name", [PLANAR, SPATIAL])
def test_wrench_path_pushes_lies_on_the_model_and_is_sum_of_contact_wrenches(repo_root, name):
    data = _file(repo_root, name)
    model = load_model(name)
    p_hat = _p_hat(model)
    path = simulate_path(model, p_hat, 12, seed=2)
    p = [p_hat[k] for k in data["parameters"]]
    s = [path.points[:, path.sensors.index(n)] for n in data["sensors"]]
    lines = data["wrenches"]
    lam = path.multipliers
    assert lam.shape == (12, len(lines)) and np.all(lam >= 0)  # every contact pushes
    # the measured wrench is sum_i lambda_i W_i, W_i = (n_i, c_i x n_i) of the file's lines
    planar = len(lines[0]["force"]) == 2
    expected = 0.0
    for i, line in enumerate(lines):
        n = _numpy(data, line["force"])(p, s).T
        c = _numpy(data, line["point"])(p, s).T
        d = _numpy(data, line.get("direction", line["force"]))(p, s).T
        moment = (c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0])[:, None] if planar else np.cross(c, d)
        expected = expected + lam[:, i:i + 1] * np.hstack([n, moment])
    wrench = ("f_x", "f_y", "m_z") if planar else ("f_x", "f_y", "f_z", "m_x", "m_y", "m_z")
    measured = path.points[:, [path.sensors.index(w) for w in wrench]]
    assert np.allclose(measured, expected, rtol=1e-12, atol=1e-12)
    # every equation (pose and minors) vanishes, relative to the size of its terms
    for text in data["equations"]:
        terms = sympy.Add.make_args(sympy.expand(sympy.sympify(
            str(text), locals={n: sympy.Symbol(n) for n in data["parameters"] + data["sensors"]})))
        values = _numpy(data, [str(t) for t in terms])(p, s)
        assert np.all(np.abs(values.sum(axis=0)) <= 1e-8 * np.abs(values).sum(axis=0))


def test_the_robot_moves_as_the_pose_model_does():
    # the pose walk draws first from the path's generator: same pose columns as the pose
    # model's own path of the same seed (the -ft file's first equation is the pose model's)
    ft, pose = load_model(PLANAR), load_model(PLANAR.removesuffix("-ft"))
    p_hat = _p_hat(ft)
    a, b = simulate_path(ft, p_hat, 8, seed=5), simulate_path(pose, p_hat, 8, seed=5)
    assert np.array_equal(a.points[:, :3], b.points) and b.multipliers is None


VERTEX_ON_EDGE = {  # a vertex (x, y) on the edge y = a, normal (0, 1): W = (0, 1, x)
    "name": "hand", "sensors": ["x", "y", "f_x", "f_y", "m_z"], "parameters": ["a"],
    "equations": ["y - a", "f_x", "m_z - x*f_y"]}


def test_a_model_without_lines_of_action_keeps_generic_points_and_says_so():
    hand = model_from_mapping(VERTEX_ON_EDGE)
    lined = model_from_mapping({**VERTEX_ON_EDGE, "wrenches": [{"force": [0, 1],
                                                                 "point": ["x", "y"]}]})
    store = {}
    share_paths(store)
    try:
        generic = simulate_path(hand, {"a": 0.5}, 10, seed=1)
        pushed = simulate_path(lined, {"a": 0.5}, 10, seed=1)
    finally:
        share_paths(None)
    # same name and equations: the shared store must still keep the two kinds of data apart
    assert len(store) == 2 and generic.multipliers is None
    f_y = pushed.points[:, 3]
    assert np.allclose(f_y, pushed.multipliers[:, 0]) and np.all(f_y >= 0.1)
    assert np.allclose(pushed.points[:, 4], pushed.points[:, 0] * f_y)
    notes = identifiability_evidence(hand, path_length=6, starts=4).notes
    assert any("no lines of action" in n and "generic points" in n for n in notes)
    notes = identifiability_evidence(lined, path_length=6, starts=4).notes
    assert any("lambda_i uniform in [0.1, 2]" in n for n in notes)


def test_a_wrong_minor_is_caught_by_the_self_check():
    wrong = model_from_mapping({**VERTEX_ON_EDGE, "equations": ["y - a", "f_x", "m_z - y*f_y"],
                                "wrenches": [{"force": [0, 1], "point": ["x", "y"]}]})
    with pytest.raises(ComputationError, match="do not satisfy its equation 2"):
        simulate_path(wrong, {"a": 0.5}, 6, seed=0)


def _decided(tb, models):
    """The models and pairs whose verdict the shipped base holds (status ok, same mathematics)."""
    def same(m):
        return tb.model_info(m.name).get("hash") == model_hash(m)

    def ok(*names):
        entry = tb.entry(*names)
        return entry is not None and entry.status == "ok"

    kept = [m for m in models if same(m)]
    return ([m for m in kept if ok(m.name)],
            [(a, b, None) for a, b in combinations(kept, 2)
             if set(a.sensors) == set(b.sensors) and ok(a.name, b.name)])


def test_catalogue_wrench_models_agree_with_the_theorem_base(repo_root):
    tb = open_base()
    if tb is None:
        pytest.skip("no theorem base")
    files = sorted((repo_root / "library" / "principal_contacts").glob("*-ft.yaml"))
    models, pairs = _decided(tb, [load_model(f) for f in files])
    tb.close()
    assert len(models) >= 4 and len(pairs) >= 4  # the planar states, the face-face state
    report = crosscheck(models, pairs, path_length=8, starts=6)
    checks = report.identifiability + report.distinguishability
    assert all(c.source == "theorem-base" and c.numeric is not None for c in checks)
    bad = [f.line() for f in report.findings if f.kind in ("disagreement", "unverified")]
    assert not bad, "\n".join(bad)
    assert all(any("lambda_i uniform" in n for n in c.numeric.notes)
               for c in report.identifiability)


def test_paper_cprime_and_d_with_wrench_stay_indistinguishable_numerically():
    # the 90-degree rotation witness of Example 4, q = (p1, p2, p4, -p3, p7, p8, p9, p10),
    # maps the face normal (p1 p4, p2 p4, p3) to D's (q1 q3, q2 q3, -q4): the same line of
    # action through the same vertex, so the same contact wrench and the same wrench data
    cf, df = force_torque(load_model("paper-Cprime")), force_torque(load_model("paper-D"))
    p_hat = _p_hat(cf)
    q_hat = dict(zip(df.parameters, [p_hat[k] for k in
                                     ("p1", "p2", "p4", "p3", "p7", "p8", "p9", "p10")]))
    q_hat["q4"] = -q_hat["q4"]
    path = simulate_path(cf, p_hat, 10, seed=0)
    for model, point in ((cf, p_hat), (df, q_hat)):
        f = sympy.lambdify([sympy.Symbol(v) for v in model.parameters + model.sensors],
                           list(model.equations), modules="numpy")
        columns = [path.points[:, path.sensors.index(n)] for n in model.sensors]
        residual = f(*[point[k] for k in model.parameters], *columns)
        assert np.max(np.abs(residual)) < 1e-9
    r = fit_evidence(cf, df, path_length=10, starts=8)
    assert r.verdict is Distinguishability.INDISTINGUISHABLE
    assert r.coefficient_verdict is Distinguishability.INDISTINGUISHABLE
    assert all(d.verdict == "fits" and d.coefficient_fit for d in r.directions.values())
