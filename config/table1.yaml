# Table 1 of the seed paper (shared/seed/paper.md), "Simulation parameters and
# initial condition for the Uncavitated Short Bearing and for the Cavitated
# (pi-Film) Short Bearing".  This file is the single source of truth for the
# five cases: code never repeats these numbers.
#
# Units are SI throughout, with one exception kept on purpose because the
# Table and its users speak it: `speed` is the shaft speed in Hz (rev/s); the
# model converts it to rad/s (omega = 2*pi*speed).  The Table's p0 = 2 bar is
# stored as supply_pressure = 2.0e5 Pa.
#
# `mass` is the Table's m: the disc mass per bearing (the disc is 2m, Fig. 1),
# so the static load per bearing is W = mass * gravity.
# The Table does not give g; 9.81 m/s^2 is the value used here (override with
# --set gravity=...).
#
# duration / dt: the Table's "Time" and "Fixed-step size" rows, per bearing model.

defaults:
  gravity: 9.81            # m/s^2

cases:
  1:
    mass: 10.0             # kg
    stiffness: 1.0e6       # N/m
    unbalance: 1.0e-4      # m
    journal_radius: 5.0e-2 # m
    bearing_length: 5.0e-2 # m
    viscosity: 2.0e-2      # Pa s (the Table writes kg/s)
    speed: 50.0            # Hz
    clearance: 1.0e-4      # m
    supply_pressure: 2.0e5 # Pa (2 bar)
    initial: {xc: 0.0, vxc: 0.0, yc: -1.0e-5, vyc: 0.0, xj: 0.0, yj: -1.0e-5}
    duration: {uncavitated: 1.0e3, cavitated: 5.0e2}   # s
    dt: {uncavitated: 1.0e-4, cavitated: 1.0e-4}       # s
  2:
    mass: 1.5
    stiffness: 4.0e6
    unbalance: 1.0e-3
    journal_radius: 1.6e-2
    bearing_length: 1.6e-2
    viscosity: 3.4e-2
    speed: 100.0
    clearance: 3.16e-5
    supply_pressure: 2.0e5
    initial: {xc: 0.0, vxc: 0.0, yc: -1.0e-5, vyc: 0.0, xj: 0.0, yj: -1.0e-6}
    duration: {uncavitated: 1.0e3, cavitated: 3.0e3}
    dt: {uncavitated: 1.0e-4, cavitated: 1.0e-3}
  3:
    mass: 50.0
    stiffness: 1.0e7
    unbalance: 1.0e-5
    journal_radius: 2.0e-2
    bearing_length: 2.0e-2
    viscosity: 2.5e-2
    speed: 15.92
    clearance: 3.16e-5
    supply_pressure: 2.0e5
    initial: {xc: 0.0, vxc: 0.0, yc: -5.0e-6, vyc: 0.0, xj: 0.0, yj: -1.0e-6}
    duration: {uncavitated: 1.0e3, cavitated: 3.0e3}
    dt: {uncavitated: 1.0e-3, cavitated: 1.0e-4}
  4:
    mass: 2.0
    stiffness: 3.0e5
    unbalance: 1.0e-5
    journal_radius: 5.0e-3
    bearing_length: 5.0e-3
    viscosity: 2.0e-2
    speed: 31.83
    clearance: 1.0e-5
    supply_pressure: 2.0e5
    initial: {xc: 0.0, vxc: 0.0, yc: -6.0e-5, vyc: 0.0, xj: 0.0, yj: -1.0e-6}
    duration: {uncavitated: 3.0e3, cavitated: 2.0e3}
    dt: {uncavitated: 1.0e-3, cavitated: 1.0e-4}
  5:
    mass: 2.0
    stiffness: 3.0e5
    unbalance: 1.0e-5
    journal_radius: 5.0e-3
    bearing_length: 5.0e-3
    viscosity: 2.0e-2
    speed: 31.83
    clearance: 1.0e-5
    supply_pressure: 2.0e5
    initial: {xc: 1.0e-5, vxc: 0.0, yc: 1.0e-5, vyc: 0.0, xj: 1.0e-6, yj: 1.0e-6}
    duration: {uncavitated: 3.0e3, cavitated: 2.0e3}
    dt: {uncavitated: 1.0e-3, cavitated: 1.0e-4}
