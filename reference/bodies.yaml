# The bodies the companion runs on: their elements and where each comes from.
# A body is given to a section by the parameters of body.body_params: name, e,
# period_days (days), sigma (planar) or moments [A, B, C] (3D), a_au (au; labels only).
# `paper: true` marks the paper's own bodies: REPRODUCTION.md compares a result with the
# paper only when the result's body is one of these (hy51lib.publish.report).
bodies:
  hy51:
    name: "2006 HY51"
    e: 0.9684
    period_days: 1523.0925
    sigma: 0.2
    a_au: 2.59
    paper: true
    source: >-
      Makarov, Goldin & Veras: e = 0.9684, P = 4.17 yr (of 365.25 d), a = 2.59 au (JPL
      Small-Body Database); sigma = (B - A)/C = 0.2 is the triaxiality of the paper's
      planar runs (an assumed shape).
  hy51-3d:
    name: "2006 HY51 (3D)"
    e: 0.9684
    period_days: 1523.0925
    moments: [0.7039041296470945, 0.8649988183054471, 1.0]
    a_au: 2.59
    paper: true
    source: >-
      The paper's 3D run: (B-A)/C = 0.1611, (C-A)/B = 0.3423, (C-B)/A = 0.1918; the moments
      are the least-squares solution of these three ratios with C = 1
      (hy51lib.body.moments_from_ratios).
  hy51-e098:
    name: "2006 HY51 at e = 0.98"
    e: 0.98
    period_days: 1523.0925
    sigma: 0.2
    a_au: 2.59
    paper: false
    source: >-
      2006 HY51 with the eccentricity raised to 0.98: the case the authors' published
      script notes needs aphelion spins up to about 2300 n.
  phaethon:
    name: "3200 Phaethon"
    e: 0.890
    period_days: 523.5
    sigma: 0.1
    a_au: 1.271
    paper: false
    source: >-
      a = 1.271 au, e = 0.890, P = 523.5 d (JPL Small-Body Database, rounded); its
      triaxiality is not known: sigma = 0.1 is assumed.
