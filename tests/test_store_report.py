import json
import math

import numpy as np
import pytest

from hy51lib import HY51
from hy51lib.publish import report
from hy51lib.run import outputs, paths, store


def test_stable_hash_order_independent_and_sensitive():
    a = {"x": 1.0, "y": [1, 2], "body": HY51}
    b = {"body": HY51, "y": [1, 2], "x": 1.0}
    assert store.stable_hash(a) == store.stable_hash(b)
    assert store.stable_hash(a) != store.stable_hash({**a, "x": 1.0 + 1e-15})
    assert store.stable_hash({"b": HY51}) != store.stable_hash({"b": HY51.replace(sigma=0.21)})
    assert store.stable_hash(np.arange(3.0)) != store.stable_hash(np.arange(3.0) + 1)


def test_memo_caches_and_recovers_from_corruption(tmp_path):
    calls = []

    def compute():
        calls.append(1)
        return {"a": np.arange(4.0)}

    d1 = store.memo(tmp_path, "t", {"k": 1}, compute, verbose=False)
    d2 = store.memo(tmp_path, "t", {"k": 1}, compute, verbose=False)
    assert len(calls) == 1 and np.array_equal(d1["a"], d2["a"])
    store.memo(tmp_path, "t", {"k": 2}, compute, verbose=False)
    assert len(calls) == 2
    f = next(tmp_path.glob("t-*.npz"))
    f.write_bytes(f.read_bytes()[:50])
    with pytest.warns(UserWarning, match="unreadable"):
        store.memo(tmp_path, "t", {"k": 1}, compute, verbose=False)
    assert not list(tmp_path.glob(".*.tmp"))


def test_checksum_detects_tampering(tmp_path):
    p = tmp_path / "x.npz"
    store.save_npz(p, a=np.arange(5))
    assert np.array_equal(store.load_npz(p)["a"], np.arange(5))
    with np.load(p) as z:
        data = {k: z[k] for k in z.files}
    data["a"] = data["a"] + 1
    np.savez(p, **data)
    with pytest.raises(ValueError, match="checksum"):
        store.load_npz(p)


def _mini_root(tmp_path, rows, results):
    (tmp_path / "reference").mkdir()
    import yaml
    (tmp_path / "reference" / "paper_values.yaml").write_text(yaml.safe_dump({"rows": rows}))
    (tmp_path / "reference" / "bodies.yaml").write_text(
        (paths.project_root() / "reference" / "bodies.yaml").read_text())
    for sec, doc in results.items():
        outputs.save_results(sec, "paper", doc, root=tmp_path)
    return tmp_path


def test_reproduction_table_statuses(tmp_path):
    rows = [
        {"section": "s", "key": "a", "where": "Fig", "quantity": "a", "paper": 1.0, "compare": "abs", "tolerance": 0.1},
        {"section": "s", "key": "b", "where": "Fig", "quantity": "b", "paper": 1.0, "compare": "abs", "tolerance": 0.1},
        {"section": "s", "key": "c", "where": "Fig", "quantity": "c", "paper": "4169:4", "compare": "equal"},
        {"section": "s", "key": "d", "where": "Fig", "quantity": "d", "paper": 2.0, "compare": "factor", "tolerance": 1.5},
        {"section": "s", "key": "e", "where": "Fig", "quantity": "e", "paper": [1.0, 2.0], "compare": "abs", "tolerance": 0.01},
        {"section": "t", "key": "z", "where": "Fig", "quantity": "z", "paper": 3.0, "compare": "abs", "tolerance": 1},
    ]
    root = _mini_root(tmp_path, rows, {"s": {"a": 1.05, "b": 1.5, "c": "4169:4", "d": 3.5,
                                             "e": [1.0, 2.005]}})
    table = {r["key"]: r["status"] for r in report.reproduction_table(root)}
    assert table == {"a": "agrees", "b": "differs", "c": "agrees", "d": "differs",
                     "e": "agrees", "z": "not computed"}
    md = report.write_reproduction(root).read_text()
    assert "| Fig | a (`s.a`) | 1 | 1.05 |" in md and "not computed" in md


def test_rows_compare_only_results_of_the_papers_body(tmp_path):
    # The same statistic three times: of the paper's body, of another body, and recorded
    # before results named their body (then of 2006 HY51).
    from hy51lib.body import read_bodies
    bodies = read_bodies((paths.project_root() / "reference" / "bodies.yaml").read_text())
    row = {"where": "Fig", "quantity": "a", "key": "a", "paper": 1.0, "compare": "abs",
           "tolerance": 0.1}
    rows = [dict(row, section=s) for s in ("p", "o", "l")]
    root = _mini_root(tmp_path, rows, {
        "p": {"body": bodies["hy51"]["body"].as_dict(), "a": 1.5}, "l": {"a": 1.02}})
    # save_results puts another body's result in its own folder; one put by hand among
    # the paper's is still not compared
    phaethon = {"section": "o", "body": bodies["phaethon"]["body"].as_dict(), "a": 1.0}
    assert outputs.save_results("o", "paper", phaethon, root=root) == \
        root / "results" / "phaethon" / "paper" / "o.json"
    (root / "results" / "paper" / "o.json").write_text(json.dumps(phaethon))
    table = {r["section"]: (r["status"], r["ours"]) for r in report.reproduction_table(root)}
    assert table == {"p": ("differs", 1.5), "o": ("other body", 1.0), "l": ("agrees", 1.02)}
    # the body's name and a do not change a result: HY51 renamed is still the paper's
    renamed = HY51.replace(name="another label", a=None).as_dict()
    assert report.of_the_papers_body({"body": renamed}) and report.of_the_papers_body({})
    assert not report.of_the_papers_body({"body": HY51.replace(e=0.98).as_dict()})


def test_the_bodies_file():
    from hy51lib import HY51_3D
    from hy51lib.body import read_bodies
    text = (paths.project_root() / "reference" / "bodies.yaml").read_text()
    b = read_bodies(text)
    assert b["hy51"]["body"] == HY51 and b["hy51-3d"]["body"].key() == HY51_3D.key()
    assert {k for k, v in b.items() if v["paper"]} == {"hy51", "hy51-3d"}
    assert b["phaethon"]["body"].e == 0.89 and "assumed" in b["phaethon"]["source"]
    with pytest.raises(ValueError, match="paper must be true"):
        read_bodies(text.replace("    paper: false\n    source: >-\n      a = 1.271",
                                 "    paper: true\n    source: >-\n      a = 1.271"))
    for bad, field in (("e: 0.890", "e: 1.5"), ("sigma: 0.1", "sigma: 0.1\n    colour: red"),
                       ("paper: false\n    source: >-\n      a = 1.271", "source: >-\n      a = 1.271")):
        with pytest.raises(ValueError, match="phaethon"):
            read_bodies(text.replace(bad, field) if bad in text else text + "!")


def test_save_results_jsonable(tmp_path):
    (tmp_path / "reference").mkdir()
    out = outputs.save_results("x", "ci", {"a": np.float64(1.5), "b": np.arange(3), "c": math.nan,
                                          "d": np.bool_(True)}, root=tmp_path)
    doc = json.loads(out.read_text())
    assert doc["a"] == 1.5 and doc["b"] == [0, 1, 2] and doc["c"] is None and doc["d"] is True
    assert out.parent == tmp_path / "results" / "ci"
    with pytest.raises(ValueError, match="mode must be one of"):
        paths.folders("full", tmp_path)


def test_paper_and_ci_outputs_are_separate(tmp_path):
    p, c = paths.folders("paper", tmp_path), paths.folders("ci", tmp_path)
    assert p["figures"] == tmp_path / "figures"
    assert c["figures"] != p["figures"] and c["results"] != p["results"]
    assert c["cache"] != p["cache"]


def test_reference_file_is_consistent():
    rows = report.reference_rows()
    kinds = {"abs", "rel", "factor", "equal", "bool", "at_most", "at_least", "info"}
    for r in rows:
        assert {"section", "key", "where", "quantity"} <= set(r)
        assert r.get("compare", "abs") in kinds
        assert set(r) <= {"section", "key", "where", "quantity", "paper", "compare",
                          "tolerance", "note", "unreached"}, r["key"]
        if r.get("compare", "abs") in ("abs", "rel", "factor"):
            assert "tolerance" in r, r
        # What the paper does not state has no paper value, and nothing to compare with;
        # a stated value shown only for information says why it is not compared.
        if r.get("paper") is None:
            assert r.get("compare") == "info", r["key"]
        elif r.get("compare") == "info":
            assert r.get("note"), r["key"]
    keys = [(r["section"], r["key"]) for r in rows]
    assert len(keys) == len(set(keys)), "a quantity listed twice"


def test_every_differing_row_has_a_note():
    # A "differs" in the committed table must say why (the companion explains, never hides).
    rows = report.reproduction_table()
    bare = [r["key"] for r in rows if r["status"] == "differs" and not r.get("note")]
    assert not bare, f"rows that differ without a note: {bare}"


def test_bounds_are_compared_as_bounds(tmp_path):
    rows = [{"section": "s", "key": "x", "where": "-", "quantity": "q", "paper": 0.17,
             "compare": "at_most"},
            {"section": "s", "key": "y", "where": "-", "quantity": "q", "paper": 0.2,
             "compare": "at_least"}]
    root = _mini_root(tmp_path, rows, {"s": {"x": 0.08, "y": 0.19}})
    table = {r["key"]: r["status"] for r in report.reproduction_table(root)}
    assert table == {"x": "agrees", "y": "differs"}


def test_a_quantity_beyond_the_run_is_compared_by_its_bound(tmp_path):
    """A quantile the run did not reach (None) is shown as "> bound" (the row's
    ``unreached`` key) and differs only when the bound alone is outside the tolerance."""
    rows = [{"section": "s", "key": f"q{i}", "where": "-", "quantity": "q", "paper": 6.5e6,
             "compare": "factor", "tolerance": 1.5, "unreached": "orbits"} for i in (1, 2)]
    rows.append({"section": "s", "key": "q3", "where": "-", "quantity": "q", "paper": 1e7,
                 "compare": "factor", "tolerance": 1.5, "unreached": "orbits"})
    rows.append({"section": "s", "key": "q4", "where": "-", "quantity": "q", "paper": 2e8,
                 "compare": "abs", "tolerance": 1e7})
    rows += [{"section": "s", "key": f"q{i}", "where": "-", "quantity": "q", "paper": p,
              "compare": "at_least", "unreached": "orbits"} for i, p in ((5, 1e7), (6, 2e7))]
    root = _mini_root(tmp_path, rows, {"s": {"q1": None, "q2": 8e6, "q3": None, "q4": None,
                                             "q5": None, "q6": None, "orbits": 1.2e7}})
    table = {r["key"]: (r["status"], r["ours_text"]) for r in report.reproduction_table(root)}
    # 1.2e7 / 6.5e6 = 1.85 > 1.5: beyond the bound it is certainly outside the factor
    assert table["q1"] == ("differs", "> 1.2e+07")
    assert table["q2"] == ("agrees", "8e+06")
    assert table["q3"] == ("undetermined", "> 1.2e+07")    # 1.2 < 1.5: could still agree
    assert table["q4"][0] == "not computed"                # no bound named: not guessed
    assert table["q5"][0] == "agrees"          # above 1.2e7, so at least the paper's 1e7
    assert table["q6"][0] == "undetermined"    # above 1.2e7 says nothing of "at least 2e7"
    assert "| q (`s.q1`) | 6.5e+06 | > 1.2e+07 |" in report.write_reproduction(root).read_text()


def test_the_readme_glance_is_the_rendering_of_the_committed_results(tmp_path):
    """Every number of the README's glance comes from results/paper (make report writes
    it): the committed README is what the committed results render to, and a changed
    result changes it."""
    import json
    import shutil
    from hy51lib.publish import glance
    root = paths.project_root()
    text = (root / "README.md").read_text(encoding="utf-8")
    block = text.split(glance.START + "\n", 1)[1].split(glance.END, 1)[0]
    assert block == glance.render(root), "README glance is stale: run make report"
    table = text.split(glance.TIMING_START + "\n", 1)[1].split(glance.TIMING_END, 1)[0]
    assert table == glance.render_timings(root), "README timing table is stale: make report"
    floor = text.split(glance.FLOOR_START + "\n", 1)[1].split(glance.FLOOR_END, 1)[0]
    assert floor == glance.render_walk_floor(root), "README walk floor is stale: make report"
    # a copy of the project with one result changed renders differently
    for d in ("results", "reference"):
        shutil.copytree(root / d, tmp_path / d)
    shutil.copy(root / "README.md", tmp_path / "README.md")
    f = tmp_path / "results" / "paper" / "euler3d.json"
    doc = json.loads(f.read_text())
    doc["escape_spin_rates_orbits"] = 999
    f.write_text(json.dumps(doc))
    glance.write_glance(tmp_path)
    assert "(999 orbits)" in (tmp_path / "README.md").read_text(encoding="utf-8")


def _floor(tmp_path, doc):
    import json
    from hy51lib.publish import glance
    (tmp_path / "results" / "paper").mkdir(parents=True, exist_ok=True)
    (tmp_path / "results" / "paper" / "captures.json").write_text(json.dumps(doc))
    return " ".join(glance.render_walk_floor(tmp_path).split())     # unwrapped


def test_the_walk_floor_is_every_maps_orbits_at_its_recorded_speed(tmp_path):
    """The README's floor of the captures' walks: the sum over the map blocks of orbits
    x ns per orbit and core, over the run's cores, and the same orbits at the B-spline
    walker's speed; each block's load average is quoted, or said to be missing; a map
    without a speed is named and left out of the time; no run, no numbers."""
    block = dict(n_trials=512, max_orbits=2.5e8)
    doc = {"_meta": {"cores": 4}, "ode_walks": {"n_walks": 32, "orbits_simulated": 1e9},
           "bspline": {"kind": "bspline", "orbits_simulated": 1.0e11, "ns_per_orbit_core": 36.0,
                       "load_average_1min": [2.0, 2.5], **block},
           "symplectic": {"kind": "symplectic", "orbits_simulated": 8.0e10,
                          "ns_per_orbit_core": 54.0, **block}}
    text = _floor(tmp_path, doc)
    # (1e11 x 36 + 8e10 x 54) ns / 4 cores = 1980 s; at 36 ns: 1.8e11 x 36 / 4 = 1620 s
    assert "walks 2 maps through 512 × 2.5e+08 orbits each" in text
    assert "1.8e+11 map orbits" in text and "`bspline`, `symplectic`)" in text
    assert "which is 33.0 min on 4 cores" in text and "still be 27.0 min" in text
    assert "B-spline map 2.0 → 2.5, area-preserving map none recorded" in text
    # the B-spline ensemble resumed wholly from checkpoints: no speed, no time
    doc["bspline"]["ns_per_orbit_core"] = None
    text = _floor(tmp_path, doc)
    assert "which is 18.0 min on 4 cores" in text and "still be" not in text
    assert "B-spline map: no speed recorded" in text
    assert "no paper run" in _floor(tmp_path, {"_meta": {"cores": 2}})


def test_the_claims_page_is_the_rendering_of_the_committed_results():
    """docs/claims.md is what ``make report`` writes from the committed results."""
    from hy51lib.publish import claims
    root = paths.project_root()
    assert (root / "docs" / "claims.md").read_text(encoding="utf-8") == claims.render(root), \
        "docs/claims.md is stale: run make report"


def test_a_claims_status_follows_its_rows():
    from hy51lib.publish.claims import status
    rows = {"a.x": "agrees", "a.y": "differs", "a.z": "reported"}
    assert status({"rows": ["a.x", "a.z"]}, rows) == "holds"
    assert status({"rows": ["a.x", "a.y"]}, rows) == "fails"
    assert status({"rows": ["a.x"], "correction": "reads otherwise"}, rows) == "corrected"
    assert status({"rows": ["a.z"]}, rows) == "not tested"
    assert status({"rows": ["a.z"], "status": "holds"}, rows) == "holds"
    with pytest.raises(ValueError, match="rows compare"):
        status({"rows": ["a.x"], "status": "fails"}, rows)


def test_each_body_has_its_own_output_folders(tmp_path):
    from hy51lib import HY51_3D
    (tmp_path / "reference").mkdir()
    (tmp_path / "reference" / "bodies.yaml").write_text(
        (paths.project_root() / "reference" / "bodies.yaml").read_text())
    e98 = HY51.replace(e=0.98, name="2006 HY51 at e = 0.98")
    assert outputs.output_of(HY51, tmp_path) is None                 # the paper's
    assert outputs.output_of(HY51_3D, tmp_path) is None
    assert outputs.output_of(HY51.replace(name="renamed"), tmp_path) is None
    assert outputs.output_of(e98, tmp_path) == "hy51-e098"           # an entry of the file
    assert outputs.output_of(e98.replace(name="My Body #2"), tmp_path) == "my-body-2"
    params = {"name": "3200 Phaethon", "e": 0.89, "period_days": 523.5, "sigma": 0.1,
              "a_au": 1.271}
    assert outputs.output_of(params, tmp_path) == "phaethon"
    f = paths.folders("ci", tmp_path, "phaethon")
    assert f["results"] == tmp_path / "results" / "phaethon" / "ci"
    assert f["figures"] == tmp_path / "results" / "phaethon" / "ci" / "figures"
    assert paths.folders("paper", tmp_path, "phaethon")["figures"] == \
        tmp_path / "figures" / "phaethon"
    for bad in ("paper", "ci", "figures", "../x", "Upper", ""):
        with pytest.raises(ValueError, match="output"):
            paths.folders("ci", tmp_path, bad)
    out = outputs.save_results("s", "ci", {"body": e98.as_dict(), "x": 1}, root=tmp_path)
    assert out == tmp_path / "results" / "hy51-e098" / "ci" / "s.json"
    assert outputs.load_results("s", "ci", tmp_path, "hy51-e098")["x"] == 1
    assert outputs.load_results("s", "ci", tmp_path) is None
