# CI-mode parameters, injected by papermill over each notebook's `parameters` cell.
# One block per section; values here are reduced trial counts, never paper values.
switching: {n_orbits: 40}
jumping: {n_orbits: 40}
island964: {}
chain: {}
atlas: {}
sigma_e: {}
euler3d: {}
captures: {}
