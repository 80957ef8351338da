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


def test_first_islands_finds_the_964_island():
    # 964:1 is a stable aligned resonance of 2006 HY51 (its centre at theta_ap = 0,
    # 964.0 n: the island964 section); 963.5 n is the 1927:2 sidewise one (the atlas)
    out = study.first_islands(HY51, 963.4, 964.1, 64, Run(None, 1))
    assert out["starts"] == 2 * 2                      # 963.5, 964.0 on two lines
    assert out["aligned"] == {"omega_n": 964.0, "commensurability": "964:1",
                              "label": "regular aligned"}
    assert out["sidewise"]["commensurability"] == "1927:2"
    assert math.isclose(out["sidewise"]["omega_n"], 963.5)
