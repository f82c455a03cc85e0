# uwbloc simulated arena: four Crazyflies in the default scenario's realistic room, ranging in TWR
# time slots (`uwbloc sim --scenario classroom`; docs/multi-tag.md). Every key of the default
# scenario (`uwbloc sim --print-scenario`) may be added; `tags:` lists the Crazyflies. Each deck
# has its own radio errors (antenna delay, pattern; docs/simulation.md) and its own NLOS links.

duration_s: 30.0
seed: 1

anchors:
  1: {x: 0.0, y: 0.0, z: 0.2}
  2: {x: 0.0, y: 6.0, z: 0.2}
  3: {x: 6.0, y: 0.0, z: 0.2}
  4: {x: 6.0, y: 6.0, z: 0.2}
  5: {x: 2.0, y: 3.0, z: 2.9}
  6: {x: 4.0, y: 3.0, z: 2.9}

# One entry per Crazyflie: a name (its recording's folder), its Crazyradio address (ten hex
# digits; the last byte makes its UWB address and, modulo the slot count, its slot), the path
# it flies (the keys of `trajectory:`; the scenario's when left out), when it is switched on,
# and optionally the slot the classroom registry gives it (`slot:`, instead of the address's).
tags:
  # Each flies its set-up first, as in the default scenario: on its take-off pad (start_position_m,
  # tape-measured) until 1 s after it is switched on, a 2 s climb, then 1 m along its body x axis
  # (the yaw set-up step), into its path.
  - name: cf1
    address: E7E7E7E701
    start_position_m: [1.6, 1.8, 0.0]
    trajectory: {kind: circle, center: [1.8, 1.8, 1.0], radius_m: 0.8, speed_mps: 0.8,
                 pad_s: 1.0, climb_speed_mps: 0.5, takeoff_m: 1.0}
  - name: cf2
    address: E7E7E7E702
    start_s: 0.4
    start_position_m: [4.0, 1.8, 0.0]
    trajectory: {kind: circle, center: [4.2, 1.8, 1.2], radius_m: 0.8, speed_mps: 0.8,
                 pad_s: 1.4, climb_speed_mps: 0.6, takeoff_m: 1.0}
  - name: cf3
    address: E7E7E7E703
    start_s: 0.8
    start_position_m: [0.8, 4.2, 0.0]
    trajectory: {kind: figure8, center: [1.8, 4.2, 1.4], radius_m: 0.9, speed_mps: 0.8,
                 pad_s: 1.8, climb_speed_mps: 0.7, takeoff_m: 1.0}
  - name: cf4
    address: E7E7E7E704
    start_s: 1.2
    start_position_m: [2.6, 3.6, 0.0]
    trajectory: {kind: waypoints, speed_mps: 0.6, pad_s: 2.2, climb_speed_mps: 0.4, takeoff_m: 1.0,
                 points: [[3.6, 3.6, 0.8], [4.8, 3.6, 1.2], [4.8, 4.8, 1.6], [3.6, 4.8, 1.2], [3.6, 3.6, 0.8],
                          [4.8, 3.6, 1.2], [4.8, 4.8, 1.6], [3.6, 4.8, 1.2], [3.6, 3.6, 0.8], [4.8, 3.6, 1.2],
                          [4.8, 4.8, 1.6], [3.6, 4.8, 1.2], [3.6, 3.6, 0.8]]}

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

# The set-up before the flight, as in a real room: the anchors self-localize through the base
# station (`uwbloc calibrate --sim` on this arena) and the host flies on the result.
setup:
  anchors: calibrate          # calibrate | scenario (the true positions: maths checks only)
  offset_m: [0.0, 0.0, 0.2]   # calibrate --offset: the reference anchors stand 20 cm high
  delays: auto                # calibrate --delays
  rangings: 20                # calibrate --rangings

# Every Crazyflie's host: the default scenario's (its own pad from its tag entry), and four time
# slots (`uwbloc sim --slots 0` flies them without, as several Crazyflies range today: their
# exchanges collide).
host:
  slots: 4
  start_hold_s: 0.9
  attitude:
    invert_pitch: true
    yaw_setup_s: [3.0, 4.6]   # the yaw offset measured on each take-off segment (3-5 s after power-on)
