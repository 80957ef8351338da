"""The eccentricity study: its parameters, and its island finder on a known island."""
import math

import pytest

from hy51lib import HY51
from hy51lib.body import body_from_params
from hy51lib.studies import eccentricity as study
from hy51lib.studies.captures.params import Run


def test_the_defaults_are_valid_and_the_papers_body():
    p = study.validate({})
    assert p == study.DEFAULTS and body_from_params(p) == HY51
    assert 0.9684 in p["e_values"]


@pytest.mark.parametrize("bad, name", [
    (dict(e_values=[]), "e_values"), (dict(e_values=[0.9, 0.9]), "e_values"),
    (dict(e_values=[1.0]), "e_values"), (dict(n_walks=1), "n_walks"),
    (dict(n_orbits=10), "n_orbits"), (dict(quiets=[0]), "quiets"),
    (dict(fit_range=[10.0, 5.0]), "fit_range"), (dict(island_from=1.2, island_to=1.1),
                                                  "island_to"),
    (dict(sigma=0.0), "sigma"), (dict(e_value=[0.9]), "e_value"),
])
def test_bad_parameters_are_refused(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_first_islands_are_the_lowest_with_a_stable_centre():
    # 964:1 is 2006 HY51's lowest stable aligned resonance (its centre at theta_ap = 0,
    # 964.0 n: the island964 section) and 1927:2 (963.5 n) its lowest sidewise one, the
    # paper's lowest regular state; below them, from 950 n, starts stay locked to their
    # p/q around centres that have period-doubled (the atlas: trace < -2), and are no
    # stable resonance.
    out = study.first_islands(HY51, 950.0, 964.1, 64, Run(None, 2))
    assert out["starts"] == 2 * 29                     # 950.0, 950.5, ..., 964.0 on two lines
    a, s = out["aligned"], out["sidewise"]
    assert (a["omega_n"], a["commensurability"], a["label"]) == (964.0, "964:1",
                                                                 "regular aligned")
    assert (s["commensurability"], s["label"]) == ("1927:2", "regular sidewise")
    assert math.isclose(s["omega_n"], 963.5)
    for x in (a, s):
        assert abs(x["centre_trace"]) < 2 and abs(x["centre_omega_n"] - x["omega_n"]) < 1e-3
        assert x["unstable_below"] >= 10             # the period-doubled ones below


def test_first_islands_none_stable_is_none_and_cached(tmp_path):
    # 950-961 n of 2006 HY51: starts stay locked on both lines, around centres that
    # have all period-doubled (the atlas: no island with a stable centre there).  None
    # on both lines, from a fresh computation and from the memo alike.
    runs = [study.first_islands(HY51, 950.0, 961.0, 64, Run(tmp_path, 2)) for _ in range(2)]
    assert runs[0] == runs[1]
    assert runs[0]["aligned"] is None and runs[0]["sidewise"] is None
    assert len(list(tmp_path.glob("eccentricity-centres-*.npz"))) == 2
