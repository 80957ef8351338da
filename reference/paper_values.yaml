# The paper's reported values (Makarov, Goldin & Veras), for comparison only.
# One row per quantity.  `key` is a (dotted) key of results/paper/<section>.json.
# compare: abs | rel | factor (within a multiplicative factor) | equal | bool |
#          at_most | at_least | info (nothing to compare with a number).
# These are the paper's numbers for comparison only: no code reads them as results.
rows:
  # --- captures (Figs. 1-2) -------------------------------------------------------
  - {section: captures, key: n_trials, where: "§2", quantity: "random-walk trials", paper: 512, compare: equal}
  - {section: captures, key: max_orbits, where: "§2", quantity: "orbits per trial", paper: 2.5e8, compare: rel, tolerance: 0.0}
  - {section: captures, key: fraction_captured, where: "§2", quantity: "fraction of trials ending captured", paper: 1.0, compare: abs, tolerance: 0.01, note: "the §2 headline: on our B-spline map only part of the walks are captured by 2.5e8 orbits, and later; the captures notebook's verdict explains why (capture rate tracks the map's area-preservation error)"}
  - {section: captures, key: capture_orbits_q25, where: "§2", quantity: "25 % of trials captured within (orbits)", paper: 2.5e6, compare: factor, tolerance: 1.5, note: "follows from the capture statistics of the map: see the §2 verdict (fraction_captured)"}
  - {section: captures, key: capture_orbits_q50, where: "§2", quantity: "50 % of trials captured within (orbits)", paper: 6.5e6, compare: factor, tolerance: 1.5, note: "follows from the capture statistics of the map: see the §2 verdict (fraction_captured)"}
  - {section: captures, key: regular_fraction, where: "§4", quantity: "fraction in regular resonances", paper: 0.667, compare: abs, tolerance: 0.1, note: "follows from the capture statistics of the map: see the §2 verdict (fraction_captured)"}
  - {section: captures, key: regular_capture_orbits_q90, where: "§3", quantity: "90 % of regular captures within (orbits)", paper: 1.1e7, compare: factor, tolerance: 1.5, note: "follows from the capture statistics of the map: see the §2 verdict (fraction_captured)"}
  - {section: captures, key: regular_capture_orbits_median, where: "§3", quantity: "median regular capture (orbits)", paper: 3.4e6, compare: factor, tolerance: 1.5, note: "follows from the capture statistics of the map: see the §2 verdict (fraction_captured)"}
  - {section: captures, key: lowest_regular_state_n, where: "§2", quantity: "lowest high-spin end state (n)", paper: 963.5, compare: abs, tolerance: 0.5, note: "our walks end in regular resonances below 963.5 n too (the atlas finds stable κ:1 and κ:2 islands down to 950 n); which end states occur depends on the capture statistics of the map (see the §2 verdict)"}
  - {section: captures, key: lowest_regular_commensurability, where: "§2", quantity: "its commensurability", paper: "1927:2", compare: equal, note: "the state below (lowest_regular_state_n) differs, so does its commensurability"}
  - {section: captures, key: low_end_fraction, where: "§2", quantity: "fraction stuck at the low end of ω", paper: null, compare: info}
  - {section: captures, key: omega_min_n, where: "§2, Fig. 1", quantity: "chaotic range, lower end (n)", paper: 12, compare: factor, tolerance: 1.5, note: "the walks of our map reach ω ≈ 0 n (a slow-rotation end, 'low_end_fraction'); the paper's Fig. 1 shows the chaotic sea ending near 12 n. Direct integration from low-spin states also goes below 2 n (direct_low_end_omega_min_n), so the lower end is not an artefact of our table"}
  - {section: captures, key: omega_max_n, where: "§2, Fig. 1", quantity: "chaotic range, upper end (n)", paper: 1100, compare: factor, tolerance: 1.1}
  - {section: captures, key: example_capture_orbits, where: "Fig. 1", quantity: "example walk captured after (orbits)", paper: 7.92e6, compare: info, note: "a different random walk: the paper's seed is not published, so only the character (chaotic, then captured) is comparable"}
  - {section: captures, key: escaped_after_capture_fraction, where: "§2", quantity: "captured walks that leave their band within 1e7 more map orbits", paper: null, compare: info, note: "not stated in the paper, which does not test permanence; a capture declared by the published detector is not always a resonance of the map"}
  - {section: captures, key: convergence_fraction_captured_range, where: "§2", quantity: "fraction captured by 5e7 orbits across table grids (convergence study)", paper: null, compare: info, note: "capture statistics track the table's area-preservation error (det J - 1), not its value error: coarser grids capture 3-5x more often; see captures.json convergence"}
  - {section: captures, key: ode_confirmed_fraction, where: "§3", quantity: "end states confirmed by direct integration", paper: null, compare: info, note: "the paper says that some end points were confirmed by direct integration and gives no fraction; ours confirms an end state when the ODE from it stays in the same band and class (captures notebook)"}
  # --- island964 (Fig. 3) ---------------------------------------------------------
  - {section: island964, key: center_omega_n, where: "Fig. 3", quantity: "964:1 island centre (n)", paper: 964.0, compare: abs, tolerance: 0.05, note: "the paper's text places this island 'around ω = 966.5 n', which contradicts its own Fig. 3 and the 964:1 label; the figure (964 n) is compared"}
  - {section: island964, key: half_width_theta_rad, where: "Fig. 3", quantity: "964:1 half-width in θ (rad)", paper: 0.21, compare: abs, tolerance: 0.03}
  - {section: island964, key: half_width_omega_n, where: "Fig. 3", quantity: "964:1 half-width in ω (n)", paper: 0.17, compare: abs, tolerance: 0.03}
  - {section: island964, key: kind, where: "Fig. 3", quantity: "kind", paper: "regular aligned", compare: equal}
  - {section: island964, key: escape_kick_n_per_orbit, where: "§3", quantity: "kick per orbit that removes the body from 964:1 (n); the paper: more than 0.17 n 'would probably be sufficient'", paper: 0.17, compare: at_most, note: "the paper gives an upper bound inferred from the island's half-width in ω; a constant change of ω applied at every perihelion, measured by bisection, ends the resonance at less than half of it (a single kick at the first perihelion already at ≈ 0.067 n, escape_single_kick_n), consistent with the bound"}
  # --- chain (Fig. 4) -------------------------------------------------------------
  - {section: chain, key: n_resonances, where: "Fig. 4", quantity: "adjacent sidewise half-integer resonances mapped", paper: 3, compare: equal}
  - {section: chain, key: all_sidewise, where: "Fig. 4", quantity: "all sidewise (θ ≈ π/2) with κ:2", paper: true, compare: bool}
  # --- atlas (beyond the paper: every island on 4 lines, 950-1100 n) ---------------
  - {section: atlas, key: n_islands, where: "atlas", quantity: "islands on θ_ap ∈ {0, π/4, π/2, 3π/4}, 950–1100 n", paper: null, compare: info}
  - {section: atlas, key: n_regular, where: "atlas", quantity: "regular islands", paper: null, compare: info}
  - {section: atlas, key: n_switching, where: "atlas", quantity: "switching islands", paper: null, compare: info}
  - {section: atlas, key: n_jumping, where: "atlas", quantity: "jumping islands (period-doubled centres)", paper: null, compare: info}
  - {section: atlas, key: lowest_regular_elliptic_sidewise_n, where: "atlas, §2", quantity: "lowest sidewise κ:2 island with a stable centre (n; cf. lowest end state 963.5 n)", paper: null, compare: info}
  - {section: atlas, key: captures_on_catalogue_fraction, where: "atlas, §2", quantity: "captures end states on a catalogued island", paper: null, compare: info}
  # --- sigma_e (Fig. 5) -----------------------------------------------------------
  - {section: sigma_e, key: hy51_stable, where: "Fig. 5", quantity: "HY51 (σ = 0.2) on the stable side", paper: true, compare: bool}
  - {section: sigma_e, key: sigma_crit_at_hy51_e, where: "Fig. 5", quantity: "boundary σ at e = 0.9684 (just above 0.2)", paper: 0.2, compare: at_least}
  - {section: sigma_e, key: transition_width_sigma, where: "Fig. 5", quantity: "width of the chaos/stability transition in σ (sharp)", paper: null, compare: info}
  # --- switching (Fig. 6) ---------------------------------------------------------
  - {section: switching, key: omega_mean_n, where: "Fig. 6", quantity: "switching resonance aphelion spin (n)", paper: 1042.25, compare: abs, tolerance: 0.01}
  - {section: switching, key: omega_spread_n, where: "Fig. 6", quantity: "its spread (n)", paper: 0.0006, compare: factor, tolerance: 3.0}
  - {section: switching, key: commensurability, where: "Fig. 6", quantity: "commensurability", paper: "4169:4", compare: equal}
  - {section: switching, key: theta_aphelion, where: "Fig. 6", quantity: "θ_ap mod π alternates (rad)", paper: [0.7853981633974483, 2.356194490192345], compare: abs, tolerance: 0.05}
  - {section: switching, key: theta_perihelion, where: "Fig. 6", quantity: "θ_peri mod π alternates (rad)", paper: [1.5707963267948966, 3.141592653589793], compare: abs, tolerance: 0.05}
  - {section: switching, key: kind, where: "Fig. 6", quantity: "kind", paper: "switching", compare: equal}
  # --- jumping (Fig. 7) -----------------------------------------------------------
  - {section: jumping, key: omega_high_n, where: "Fig. 7", quantity: "upper ω level (n)", paper: 958.57923, compare: abs, tolerance: 0.001}
  - {section: jumping, key: omega_low_n, where: "Fig. 7", quantity: "lower ω level (n)", paper: 958.42041, compare: abs, tolerance: 0.001}
  - {section: jumping, key: theta_aphelion_mean, where: "Fig. 7", quantity: "θ_ap mod π (rad)", paper: 1.5707963267948966, compare: abs, tolerance: 0.05}
  - {section: jumping, key: offset_from_commensurability_n, where: "Fig. 7 caption", quantity: "offset of the upper level from 958.5 n, (958.5 ± 0.079) n", paper: 0.079, compare: abs, tolerance: 0.002}
  - {section: jumping, key: kind, where: "Fig. 7", quantity: "kind", paper: "jumping", compare: equal}
  - {section: jumping, key: orientation, where: "Fig. 7", quantity: "aphelion orientation", paper: "sidewise", compare: equal}
  - {section: jumping, key: theta_ap_period_orbits, where: "Fig. 7", quantity: "apparent period of θ_ap − π/2 at aphelion sampling (orbits; periodogram)", paper: null, compare: info, note: "the paper calls the variation of θ_ap 'random process-like … without any signs of a periodic libration-like modulation'; a periodogram finds one dominant frequency near the Nyquist limit of once-per-orbit sampling, which is why it looks random in a plot"}
  - {section: jumping, key: theta_ap_power_share, where: "Fig. 7", quantity: "share of the variance of θ_ap − π/2 in that one frequency", paper: null, compare: info, note: "contradicts the paper's 'random process-like' description: the modulation is periodic"}
  # --- euler3d (Fig. 8) -----------------------------------------------------------
  - {section: euler3d, key: n_orbits, where: "Fig. 8", quantity: "orbits integrated", paper: 300, compare: equal}
  - {section: euler3d, key: stable, where: "Fig. 8", quantity: "964:1 stable in 3D", paper: true, compare: bool}
  - {section: euler3d, key: omega3_libration_n, where: "Fig. 8", quantity: "free libration of Ω3 (n)", paper: 0.024, compare: factor, tolerance: 1.5, note: "our Ω3 libration measure is the largest deviation of the rate of the spin angle from 964 n (paper_measure_omega3 in euler3d.json); the paper does not define its measure"}
  - {section: euler3d, key: pitch_libration_rad, where: "Fig. 8", quantity: "free libration of the pitch (rad)", paper: 0.02, compare: factor, tolerance: 1.5, note: "the paper does not give its angle sequence; ours (x-y'-z'' Cardan, documented in hy51lib/euler3d.py) calls the middle angle y2 the pitch (0.0145 rad); the other tilt, the roll y1, librates by 0.0215 rad, closer to the paper's 0.02"}
  - {section: euler3d, key: escape_rates_escapes, where: "§5", quantity: "larger deviations of the spin rates spin out (within ≈ 200 orbits)", paper: true, compare: bool, note: "the paper attributes the escape to larger spin-rate deviations; scaling the transverse rates alone up to 500× the paper's never spins out within the search (escape_search); tilts of the spin axis and an offset of Ω3 do (next rows)"}
  - {section: euler3d, key: escape_tilts_orbits, where: "§5", quantity: "orbits to spin out, tilts of the spin axis alone (smallest escaping scale)", paper: null, compare: info, note: "not stated in the paper (it names the rates); tilts do spin out"}
  - {section: euler3d, key: escape_omega3_orbits, where: "§5", quantity: "orbits to spin out, an offset of Ω3 alone (smallest escaping scale)", paper: null, compare: info, note: "not stated in the paper; an Ω3 offset does spin out"}
  - {section: euler3d, key: escape_orbits, where: "§5", quantity: "the paper's deviations all scaled together: orbits to spin out", paper: 200, compare: factor, tolerance: 2.0, note: "all of the paper's deviations scaled together (rates and tilts); the escape comes from the tilts, not the rates (rows above)"}
