# CI-mode parameters, injected by papermill over each notebook's `parameters` cell.
# One block per section; values here are reduced trial counts, never paper values.
switching: {n_orbits: 40}
jumping: {n_orbits: 40}
island964: {n_trials: 4, n_orbits: 40, step_theta: 0.1, step_omega: 0.1, step_kick: 0.05, tol_theta: 0.01, tol_omega: 0.01, tol_kick: 0.01}
chain: {scan_lo: 963.2, scan_hi: 965.8, scan_step: 0.1, scan_orbits: 30, n_orbits: 40, n_per_island: 2, step_theta: 0.1, step_omega: 0.1, tol_theta: 0.01, tol_omega: 0.01}
atlas: {omega_min: 963.0, omega_max: 966.0, scan_step: 0.1, n_orbits: 24, zooms: [[963.0, 966.0], [964.0, 965.0]]}
sigma_e: {n_sigma: 8, n_e: 8, n_scan: 11, bisect_tol: 0.002, bisect_tol_e: 0.0002, boundary_steps: 1, bench_orbits: 5}
euler3d: {n_orbits: 30, escape_orbits_max: 30, escape_grid_points: 2, escape_families: [paper, omega3], escape_scale_max: {paper: 30.0, omega3: 50.0}, escape_bisect_steps: 1}
captures: {n_trials: 32, max_orbits: 10000000, fidelity_points: 100, continue_orbits: 1000000, low_end_runs: 2, low_end_orbits: 5000, convergence_trials: 16, convergence_max_orbits: 10000000, convergence_levels: [[[1, 1, 1, 1], [2, 2, 2, 2]]], bootstrap: 500, symplectic_trials: 8, symplectic_max_orbits: 5000000, published_trials: 16, published_max_orbits: 5000000, halforbit_trials: 8, halforbit_max_orbits: 5000000, arbiter_captures: 4, entry_gali_orbits: 50, ode_walks: 2, ode_walks_orbits: 400, ode_walks_stage: 200, arbiter_ode_orbits: 300, arbiter_gali_orbits: 100, arbiter_map_orbits: 100000, stickiness_trials: 2, stickiness_orbits: 5000000, stickiness_fit_range: [10.0, 1000000.0], refinement_grids: [published, coarse, table], refinement_trials: 8, refinement_max_orbits: 5000000}
ground_truth: {zero_walks: 2, zero_orbits: 300, zero_stage: 150, sea_walks: 2, sea_orbits: 60, sea_stage: 30, quiet_orbits: 20, stickiness_quiets: [10, 20]}
explore: {n_orbits: 20}
eccentricity: {e_values: [0.9, 0.9684], n_walks: 4, n_orbits: 20000, quiets: [200, 2000], fit_range: [10.0, 10000.0], bootstrap: 100, island_from: 0.95, island_orbits: 16}
