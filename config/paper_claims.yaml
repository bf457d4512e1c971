# What the seed paper (shared/seed/paper.md, Section 3) states about each of
# its ten runs, as data for `python -m rotor_sim paper`.  Quotes are verbatim;
# `frequencies` are the spectral lines the text names (Hz); `journal_near_clearance`
# marks "a circle with a radius value very close to the radial clearance".
runs:
  - case: 1
    bearing: uncavitated
    quote: "the only significant vibration is at 50 Hz (frequency of the rotor); the steady orbit has a radius of 3 m; the steady orbit of the journal centre is a circle with a radius value very close to the radial clearance"
    frequencies: [50]
    disc_orbit_radius: 3.0
    journal_near_clearance: true
  - case: 1
    bearing: cavitated
    quote: "a periodic manner for the disc centre; the maximum amplitude of this orbit is smaller than the uncavitated bearing; the steady orbit [of the journal] is the same; the power spectrum is almost the same"
    frequencies: [50]
    journal_near_clearance: true
  - case: 2
    bearing: uncavitated
    quote: "the most relevant frequency is approximately 260 Hz ... the natural frequency of the system is 259.9 Hz; the steady orbit of the journal centre is a circle with a radius value very close to the radial clearance"
    frequencies: [260]
    journal_near_clearance: true
  - case: 2
    bearing: cavitated
    quote: "vibratory phenomena at 50 Hz and 100 Hz; the steady orbit of the journal centre is always circular but the radius is slightly less than the uncavitated one"
    frequencies: [50, 100]
    journal_near_clearance: true
  - case: 3
    bearing: uncavitated
    quote: "the steady orbit is circular and its centre is located below the axis of the bearings; considerable vibrations at frequencies of 8 and 72 Hz"
    frequencies: [8, 72]
  - case: 3
    bearing: cavitated
    quote: "the power spectrum shows the same vibratory phenomena. However, in this case the most relevant vibration is at 8 Hz"
    frequencies: [8]
  - case: 4
    bearing: uncavitated
    quote: "significant vibrations at frequencies near 15, 30 and 60 Hz, i.e., corresponding to omega/2, omega and 2 omega"
    frequencies: [15, 30, 60]
  - case: 4
    bearing: cavitated
    quote: "the oscillation is strongly non-linear; the power spectrum shows some common vibratory phenomena"
    frequencies: []
  - case: 5
    bearing: uncavitated
    quote: "the same values from Simulation 4 except for the initial conditions ... two identical systems with similar initial conditions show different resulting motions"
    frequencies: []
    differs_from_case: 4
  - case: 5
    bearing: cavitated
    quote: "the same values from Simulation 4 except for the initial conditions ... different resulting motions"
    frequencies: []
    differs_from_case: 4
