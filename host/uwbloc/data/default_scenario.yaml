# uwbloc simulated arena: the default scenario (`uwbloc sim --print-scenario` prints this file),
# a realistic room of DW1000 radios. Copy it, change what you need, and run
# `uwbloc sim --scenario my.yaml`; `uwbloc sim --scenario ideal` is the ideal world for maths
# checks. Every key is optional except `anchors`; unknown keys are refused. Units are in the key
# names; docs/simulation.md gives the physics and the published measurement behind each value.

duration_s: 30.0
seed: 1                       # same seed, same run, bit for bit
hardware_seed: null           # the devices (clocks, antenna delays and patterns); null: drawn from `seed`.
                              # Set it to fly the same hardware under several seeds (a calibration, then a flight)

# Anchor positions in metres: the same mapping as an anchors file (cfclient's format).
# A 6 x 6 x 3 m room: four anchors on low stands in the corners, two on the ceiling. Anchors
# 1, 2, 3 follow the self-calibration convention (seed 4.3.1): 1 at the origin, 3 along +x,
# 2 in the xy-plane with y > 0.
anchors:
  1: {x: 0.0, y: 0.0, z: 0.2}
  2: {x: 0.0, y: 6.0, z: 0.2}
  3: {x: 6.0, y: 0.0, z: 0.2}
  4: {x: 6.0, y: 6.0, z: 0.2}
  5: {x: 2.0, y: 3.0, z: 2.9}
  6: {x: 4.0, y: 3.0, z: 2.9}

# Several Crazyflies: `tags:`, a list of {name, address, trajectory, start_s, slot, start_position_m
# (its take-off pad)}, each with its own deck (its own radio errors), link and host pipeline (`uwbloc sim --scenario classroom` flies four; docs/multi-tag.md).
# Without it, one Crazyflie flies `trajectory`.

# Ground truth the simulated Crazyflie flies, at a constant path speed.
trajectory:
  kind: figure8               # hover | circle | figure8 | waypoints
  center: [3.0, 3.0, 1.0]     # hover point, circle centre, figure-8 centre
  radius_m: 1.5               # circle radius; figure-8 half-width (its half-height is radius/2)
  speed_mps: 1.0
  points: []                  # waypoints: [[x, y, z], ...], flown once through a smooth spline
  yaw: fixed                  # fixed | follow (head along the direction of flight)
  yaw_deg: 0.0                # the fixed heading
  # The set-up flown first: 1 s on the take-off pad on the floor, a climb to the path's height,
  # then 1 m straight along the body x axis (the yaw set-up step), into the path.
  pad_s: 1.0
  pad_z_m: 0.0
  climb_speed_mps: 0.5
  takeoff_m: 1.0
  takeoff_speed_mps: 0.5

# The DW1000 radios and the room (docs/simulation.md has the physics and the sources).
radio:
  range_noise_m: 0.015        # std of one ranging at short range (first-path jitter)...
  range_noise_per_m: 0.01     # ...growing with distance: sqrt(0.015^2 + (0.01 d)^2) m
  noise_tail_dof: 4.0         # Student t jitter (heavier tails than a Gaussian); 0 = Gaussian
  outlier_prob: 0.0           # i.i.d. outliers (the ideal scenario's NLOS); here NLOS is `nlos:`
  outlier_bias_m: 0.5
  coherence_s: 0.003          # how long one outlier draw holds for a link
  loss_prob: 0.05             # each frame is lost with this probability (4 frames per ranging)
  corrupt_prob: 0.0           # each frame gets a bit error (FCS fails) with this probability
  clock_drift_ppm: 10.0       # every crystal is off by a uniform draw in +-this
  antenna_delay_ticks: 16436  # nominal TX and RX antenna delay of a DW1000 at 64 MHz PRF
  antenna_delay_spread_ticks: 0.0   # Gaussian spread of TX/RX delays (ticks), on top of antenna_delays
  antenna_delays:             # each node's share of every range it takes part in, uniform in [lo, hi]
    anchor_bias_m: [-0.22, 0.08]
    tag_bias_m: [-0.14, -0.12]
  orientation:                # antenna pattern: bias by the direction of the other node, per node
    amplitude_m: 0.15          # peak of the even terms (towards the axis, the board's ripple)
    phase_centre_m: 0.02       # the antenna's phase centre off the node's reference point
  nlos:                       # blocked links: a two-state Markov process per link
    share: 0.03               # share of time a Crazyflie link is blocked
    anchor_share: 0.01        # the same for anchor-to-anchor links (self-localization)
    episode_s: [0.5, 5.0]     # episode length, log-uniform
    extra_m: [0.1, 1.0]       # extra path while blocked, uniform per episode
    jitter_m: 0.1             # extra std of a ranging while blocked
    body_share: 0.12          # more blocking for links below the Crazyflie's rotor plane...
    body_elevation_deg: [5.0, -10.0]  # ...ramping from 0 at +5 deg to full at -10 deg elevation
  power_bias:                 # APS011 range bias against the received level
    enabled: true
    rsl_at_1m_dbm: -58.8
  mcu_latency_us: 150.0       # from a radio interrupt to the next transmission
  mcu_jitter_us: 30.0
  anchor_failures: []         # e.g. [{id: 3, from_s: 10.0, to_s: 20.0}]: anchor 3 is off then
  anchor_changes: []          # unannounced: e.g. [{id: 4, at_s: 12.0, move_m: [0.5, 0, 0], bias_m: 0.0}]
  phy: {data_rate_kbps: 6800, prf_mhz: 64, preamble_symbols: 128}

# The Crazyradio link between host and Crazyflie.
link:
  latency_ms: 0.5             # one way
  jitter_ms: 0.2              # exponential, added to the latency
  loss_prob: 0.01             # per packet

crazyflie:
  attitude:                   # the stock firmware's estimate (seed 5.2.2)
    noise_deg: 0.3
    yaw_misalignment_deg: 3.0 # heading at power-on, off +x
    drift_threshold_dps: 60.0 # yaw drifts while turning faster than this
    drift_gain: 0.02          # degrees of drift per degree turned beyond the threshold
  firmware:                   # the deck's tag engine and distance table
    # reply_timeout_us, ranging_gap_us and stale_us default to the deck's own values, the
    # engine-parameter table of protocol/uwbloc.yaml (TAG_*); set them here only to experiment.
    threshold_mm: 0           # onboard eq. 5.2 delta-d; 0 = off (the host corrects instead);
                              # host.onboard_threshold_mm / onboard_rho_permille replace these at start
    rho_permille: 1000

# The set-up before the flight, as in a real room: the anchors self-localize through the base
# station (`uwbloc calibrate --sim` on this arena) and the host flies on the result.
setup:
  anchors: calibrate          # calibrate | scenario (the true positions: maths checks only)
  offset_m: [0.0, 0.0, 0.2]   # calibrate --offset: the reference anchors stand 20 cm high
  delays: auto                # calibrate --delays
  rangings: 20                # calibrate --rangings

# The host: polling, attitude correction, and the localizer (keys: `uwbloc sim --print-host-config`).
# Its range noise (range_std_m, default 5 cm) is its own guess, not the simulator's. What it knows
# of the room is what a user measures at set-up: the take-off pad's place (tape-measured in the
# anchors' frame; the floor is z = 0 since the reference anchors stand 0.2 m high).
host:
  poll_period_ms: 15.0
  request_timeout_ms: 5.0
  slots: null                 # TWR time slots of the room (docs/multi-tag.md); null keeps the deck's
  slot: null                  # this Crazyflie's slot; null: its radio address's last byte modulo slots
  start_position_m: [2.0, 3.0, 0.0]
  start_hold_s: 0.9
  attitude:
    invert_pitch: true        # the stock firmware's pitch has the opposite sign
    yaw_setup_s: [3.0, 4.6]   # the yaw offset measured while flying along body x (3-5 s: the take-off segment)
