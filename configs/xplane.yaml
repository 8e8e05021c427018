# X-Plane UDP telemetry map (defaults for X-Plane 11/12).
#
# DATA output: X-Plane sends b"DATA" + 1 byte + records of (index, 8 floats); -999 = unused.
# Indices shift between X-Plane versions: check the Data Output screen and edit this map.
# Each record index lists the slots (0..7) ftplan reads, the unit X-Plane sends in that slot
# and the channel it feeds. A list of slots is summed (per-engine fuel flow, per-tank fuel).
# `scale` (default 1) multiplies after the unit conversion, e.g. -1 to flip a sign convention.
#
# In X-Plane (Settings > Data Output): tick "Network via UDP" for rows 1, 3, 4, 6, 15, 16, 18,
# 20, 25, 45, 62 and your control-surface row (74 below), set the destination to this
# machine's IP and port 49003 (`--port`), and the UDP rate to 5 or more packets per second.
# Rows ticked but not mapped here are ignored (counted in the link state, not dropped).
version: "11/12"

data:
  1:    # times: real, totl, missn, timer, -, zulu, local, hobbs
    - {slot: 2, channel: sim_time_s, unit: s}
  3:    # speeds: kias, keas, ktas, ktgs, -, mph ind, mph true, mph gnd
    - {slot: 2, channel: vtrue_fps, unit: kt}
  4:    # Mach, VVI, G: mach, -, vvi fpm, -, G normal, G axial, G side
    - {slot: 0, channel: mach, unit: "-"}
    - {slot: 4, channel: nz_g, unit: g}
  6:    # atmosphere (aircraft): baro inHg, temp, -, density ratio, a kt, qbar psf, ...
    - {slot: 3, channel: rho_slugft3, unit: density_ratio}
    - {slot: 5, channel: qbar_psf, unit: psf}
  15:   # moments: M, L, N (ft-lb)
    - {slot: 0, channel: m_pitch_lbft, unit: ft-lb}
  16:   # angular velocities, in the order Q, P, R (rad/s)
    - {slot: 0, channel: q_rads, unit: rad/s}
    - {slot: 1, channel: p_rads, unit: rad/s}
    - {slot: 2, channel: r_rads, unit: rad/s}
  18:   # alpha, beta, hpath, vpath, -, -, -, slip (deg)
    - {slot: 0, channel: alpha_rad, unit: deg}
  20:   # lat, lon, alt MSL ft, alt AGL ft, ...
    - {slot: 2, channel: alt_ft, unit: ft}
  25:   # throttle commanded, per engine (ratio)
    - {slot: 0, channel: throttle, unit: "-"}
  45:   # fuel flow per engine, lb/h as labelled on X-Plane 11's Data Output screen (verify)
    - {slot: [0, 1, 2, 3, 4, 5, 6, 7], channel: fuel_flow_pps, unit: lb/h}
  62:   # fuel weights per tank, lb (index unconfirmed across versions: verify)
    - {slot: [0, 1, 2, 3, 4, 5, 6, 7], channel: fuel_lb, unit: lb}
  74:   # control-surface deflections, elev1 deg first. UNCONFIRMED index and sign:
        # X-Plane's control-surface set moves between versions; set the index your
        # Data Output screen shows and scale -1 if it reports trailing-edge-up positive.
    - {slot: 0, channel: de_rad, unit: deg}
  250:  # ftplan-private: the JSBSim stand-in's true Cm (never sent by X-Plane)
    - {slot: 0, channel: cm_true, unit: "-"}

# RREF subscriptions (client mode): one float per dataref; index = position in this list.
# Several datarefs feeding one channel are summed (engines). Units are X-Plane's.
rref_freq_hz: 5
rref:
  - {dataref: sim/flightmodel/misc/machno, channel: mach, unit: "-"}
  - {dataref: sim/weather/rho, channel: rho_slugft3, unit: kg/m^3}
  - {dataref: sim/flightmodel/position/P, channel: p_rads, unit: deg/s}
  - {dataref: sim/flightmodel/position/Q, channel: q_rads, unit: deg/s}
  - {dataref: sim/flightmodel/position/R, channel: r_rads, unit: deg/s}
  - {dataref: sim/flightmodel/position/alpha, channel: alpha_rad, unit: deg}
  - {dataref: sim/flightmodel/forces/g_nrml, channel: nz_g, unit: g}
  - {dataref: sim/flightmodel/position/true_airspeed, channel: vtrue_fps, unit: m/s}
  - {dataref: sim/flightmodel/position/elevation, channel: alt_ft, unit: m}
  - {dataref: "sim/flightmodel/engine/ENGN_FF_[0]", channel: fuel_flow_pps, unit: kg/s}
  - {dataref: sim/flightmodel/weight/m_fuel_total, channel: fuel_lb, unit: kg}
  - {dataref: sim/flightmodel/forces/M_total, channel: m_pitch_lbft, unit: N*m}
  # Aircraft-specific surface index (UNCONFIRMED): check with DataRefEditor.
  - {dataref: "sim/flightmodel2/wing/elevator1_deg[8]", channel: de_rad, unit: deg}
  - {dataref: "sim/flightmodel/engine/ENGN_thro[0]", channel: throttle, unit: "-"}
  - {dataref: sim/time/total_flight_time_sec, channel: sim_time_s, unit: s}
# No dataref gives qbar directly; in RREF mode it is derived as 0.5*rho*V^2.

# Datagrams longer than this are dropped as "oversized" (256 records + header).
max_datagram_bytes: 9221
