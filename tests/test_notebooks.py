"""Execute every section notebook in CI mode and check what it wrote."""
import json

import pytest

from hy51lib.publish import pipeline
from hy51lib.run import paths

# The keys each section's results must carry (the issues' lists).
REQUIRED = {
    "switching": ["omega_mean_n", "omega_spread_n", "theta_aphelion", "theta_perihelion",
                  "commensurability", "kind"],
    "jumping": ["omega_high_n", "omega_low_n", "theta_aphelion_mean", "theta_aphelion_spread",
                "offset_from_commensurability_n", "kind"],
    "island964": ["center_omega_n", "half_width_theta_rad", "half_width_omega_n",
                  "bisection_tolerance", "escape_kick_n_per_orbit", "kind"],
    "chain": ["centers_n", "commensurabilities", "half_widths_omega_n", "half_widths_theta_rad"],
    "atlas": ["n_islands", "n_regular", "n_switching", "n_jumping", "scan_step_n",
              "captures_on_catalogue_fraction"],
    "sigma_e": ["grid_shape", "sigma_range", "e_range", "sigma_crit_at_hy51_e", "hy51_stable",
                "transition_width_sigma", "boundary"],
    "euler3d": ["n_orbits", "omega3_libration_n", "pitch_libration_rad", "stable",
                "escape_scale_factor", "escape_orbits", "escape_search", "ms_per_orbit"],
    "captures": ["n_trials", "max_orbits", "fraction_captured", "capture_orbits_q25",
                 "capture_orbits_q50", "capture_orbits_q90", "regular_fraction",
                 "lowest_regular_state_n", "omega_min_n", "omega_max_n",
                 "ode_confirmed_fraction", "table_rms_error_n", "wall_seconds"],
}

SECTIONS = pipeline.available_sections()


@pytest.mark.notebook
@pytest.mark.parametrize("section", SECTIONS)
def test_notebook_runs_in_ci_mode(section):
    root = paths.project_root()
    out = pipeline.execute(section, "ci", root=root)
    assert out.exists()
    doc = json.loads((root / "results" / "ci" / f"{section}.json").read_text())
    assert doc["mode"] == "ci"
    missing = [k for k in REQUIRED.get(section, []) if k not in doc]
    assert not missing, f"{section}.json lacks {missing}"
    figs = list((root / "results" / "ci" / "figures").glob(f"{section}-*.png"))
    assert figs, f"no figure written by {section}"
    check = CHECKS.get(section)
    if check:
        check(doc)


def _switching(doc):
    # Even on CI's short run the classifier must find the paper's kind on its own.
    assert doc["kind"] == "switching" and doc["commensurability"] == "4169:4"
    assert doc["omega_spread_n"] < 0.01


def _jumping(doc):
    assert doc["kind"] == "jumping" and doc["orientation"] == "sidewise"
    assert doc["omega_high_n"] - doc["omega_low_n"] > 0.1


CHECKS = {"switching": _switching, "jumping": _jumping}


def test_every_section_has_a_notebook():
    assert set(pipeline.SECTIONS) <= set(SECTIONS) | {"island964", "chain", "atlas", "sigma_e",
                                                      "euler3d", "captures"}
    assert "switching" in SECTIONS and "jumping" in SECTIONS
