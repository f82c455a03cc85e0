# Ten Crazyflies listening to eight TDoA anchors (uwbloc sim --scenario tdoa_classroom;
# docs/tdoa.md, docs/multi-tag.md). The anchors broadcast in a cycle of slots (`tdoa:`, the
# anchor image's ROLE=tdoa), each deck runs the deck app's tag node, switched to listening by
# its host, and each host polls its Crazyflie's TDoA pages every 15 ms. The radio is the
# default scenario's realistic one; the anchors are self-localized first (`setup:`) in their
# TWR role. `--alone` flies each Crazyflie alone in the same room ranging (TWR), the
# reference its TDoA accuracy is compared with.
duration_s: 30.0
seed: 1
mode: tdoa
tdoa:
  slot_us: 1000               # the anchor image's SLOT_US default
  slot_count: 0               # 0: one slot per anchor (8)
anchors:                      # four on the floor, four under the ceiling
  1: {x: 0.0, y: 0.0, z: 0.2}
  2: {x: 0.0, y: 6.0, z: 0.2}
  3: {x: 6.0, y: 0.0, z: 0.2}
  4: {x: 6.0, y: 6.0, z: 0.2}
  5: {x: 0.0, y: 0.0, z: 2.8}
  6: {x: 0.0, y: 6.0, z: 2.8}
  7: {x: 6.0, y: 0.0, z: 2.8}
  8: {x: 6.0, y: 6.0, z: 2.8}
tags:
  - name: cf1
    address: E7E7E7E701
    start_s: 0.0
    start_position_m: [1.20, 1.50, 0.0]
    trajectory: {kind: circle, center: [1.5, 1.5, 1.0], radius_m: 0.7, speed_mps: 0.8, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf2
    address: E7E7E7E702
    start_s: 0.1
    start_position_m: [2.70, 1.50, 0.0]
    trajectory: {kind: circle, center: [3.0, 1.5, 1.4], radius_m: 0.7, speed_mps: 0.9, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf3
    address: E7E7E7E703
    start_s: 0.2
    start_position_m: [3.50, 1.60, 0.0]
    trajectory: {kind: figure8, center: [4.5, 1.6, 1.2], radius_m: 0.8, speed_mps: 0.8, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf4
    address: E7E7E7E704
    start_s: 0.3
    start_position_m: [1.10, 3.00, 0.0]
    trajectory: {kind: circle, center: [1.5, 3.0, 1.6], radius_m: 0.6, speed_mps: 0.7, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf5
    address: E7E7E7E705
    start_s: 0.4
    start_position_m: [2.00, 3.00, 0.0]
    trajectory: {kind: figure8, center: [3.0, 3.0, 1.0], radius_m: 1.0, speed_mps: 1.0, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf6
    address: E7E7E7E706
    start_s: 0.5
    start_position_m: [4.20, 3.00, 0.0]
    trajectory: {kind: circle, center: [4.5, 3.0, 0.8], radius_m: 0.7, speed_mps: 0.8, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf7
    address: E7E7E7E707
    start_s: 0.6
    start_position_m: [1.20, 4.50, 0.0]
    trajectory: {kind: circle, center: [1.5, 4.5, 1.2], radius_m: 0.7, speed_mps: 0.9, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf8
    address: E7E7E7E708
    start_s: 0.7
    start_position_m: [2.00, 4.40, 0.0]
    trajectory: {kind: figure8, center: [3.0, 4.4, 1.8], radius_m: 0.8, speed_mps: 0.7, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf9
    address: E7E7E7E709
    start_s: 0.8
    start_position_m: [4.20, 4.50, 0.0]
    trajectory: {kind: circle, center: [4.5, 4.5, 1.4], radius_m: 0.7, speed_mps: 1.0, pad_s: 1.0, takeoff_m: 1.0}
  - name: cf10
    address: E7E7E7E70A
    start_s: 0.9
    start_position_m: [3.20, 3.00, 0.0]
    trajectory: {kind: circle, center: [3.0, 3.0, 2.0], radius_m: 1.2, speed_mps: 1.0, pad_s: 1.0, takeoff_m: 1.0}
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
setup:
  anchors: calibrate          # calibrate | scenario (the true positions: maths checks only)
  offset_m: [0.0, 0.0, 0.2]   # calibrate --offset: the reference anchors stand 20 cm high
  delays: auto                # calibrate --delays
  rangings: 20                # calibrate --rangings
host: {}
