# uwbloc simulated arena: the default scenario (`uwbloc sim --print-scenario` prints this file).
# Copy it, change what you need, and run `uwbloc sim --scenario my.yaml`. Every key is optional
# except `anchors`; unknown keys are refused. Units are in the key names.

duration_s: 30.0
seed: 1                       # same seed, same run, bit for bit
hardware_seed: null           # the devices' clocks and antenna delays; null: drawn from `seed`. Set it
                              # to fly the same hardware under several seeds (a calibration, then a flight)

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

# Several Crazyflies: `tags:`, a list of {name, address, trajectory, start_s, slot}, each with its
# own deck, link and host pipeline (`uwbloc sim --scenario classroom` flies four; docs/multi-tag.md).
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

# The DW1000 radios and the room (docs/simulation.md has the physics).
radio:
  range_noise_m: 0.05         # std of one ranging, from first-path timestamp jitter
  outlier_prob: 0.02          # a link is blocked (NLOS) for one coherence time with this probability
  outlier_bias_m: 0.5         # extra path of a blocked link
  coherence_s: 0.003          # how long one blocked-or-not draw holds for a link
  loss_prob: 0.05             # each frame is lost with this probability (4 frames per ranging)
  corrupt_prob: 0.0           # each frame gets a bit error (FCS fails) with this probability
  clock_drift_ppm: 10.0       # every crystal is off by a uniform draw in +-this
  antenna_delay_ticks: 16436  # nominal TX and RX antenna delay of a DW1000 at 64 MHz PRF
  antenna_delay_spread_ticks: 0.0   # std of each DW1000's antenna delay error (15.65 ps ticks);
                                    # uncalibrated hardware: ~50 ticks, +-10-40 cm range bias
  mcu_latency_us: 150.0       # from a radio interrupt to the next transmission
  mcu_jitter_us: 30.0
  anchor_failures: []         # e.g. [{id: 3, from_s: 10.0, to_s: 20.0}]: anchor 3 is off then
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

# The host: polling, attitude correction, and the localizer (keys: `uwbloc sim --print-host-config`).
host:
  poll_period_ms: 15.0
  request_timeout_ms: 5.0
  slots: null                 # TWR time slots of the room (docs/multi-tag.md); null keeps the deck's
  slot: null                  # this Crazyflie's slot; null: its radio address's last byte modulo slots
  attitude:
    invert_pitch: true        # the stock firmware's pitch has the opposite sign
    yaw_offset_deg: 3.0       # the heading at power-on, measured at set-up
