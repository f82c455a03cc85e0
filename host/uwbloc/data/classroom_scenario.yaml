# uwbloc simulated arena: four Crazyflies in the default scenario's room, ranging in TWR time
# slots (`uwbloc sim --scenario classroom`; docs/multi-tag.md). Every key of the default
# scenario (`uwbloc sim --print-scenario`) may be added; `tags:` lists the Crazyflies.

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
  - name: cf1
    address: E7E7E7E701
    trajectory: {kind: circle, center: [1.8, 1.8, 1.0], radius_m: 0.8, speed_mps: 0.8}
  - name: cf2
    address: E7E7E7E702
    start_s: 0.4
    trajectory: {kind: circle, center: [4.2, 1.8, 1.2], radius_m: 0.8, speed_mps: 0.8}
  - name: cf3
    address: E7E7E7E703
    start_s: 0.8
    trajectory: {kind: figure8, center: [1.8, 4.2, 1.4], radius_m: 0.9, speed_mps: 0.8}
  - name: cf4
    address: E7E7E7E704
    start_s: 1.2
    trajectory: {kind: waypoints, speed_mps: 0.6, points: [[3.6, 3.6, 0.8], [4.8, 3.6, 1.2], [4.8, 4.8, 1.6], [3.6, 4.8, 1.2], [3.6, 3.6, 0.8], [4.8, 3.6, 1.2], [4.8, 4.8, 1.6], [3.6, 4.8, 1.2], [3.6, 3.6, 0.8], [4.8, 3.6, 1.2], [4.8, 4.8, 1.6], [3.6, 4.8, 1.2], [3.6, 3.6, 0.8]]}

# Every Crazyflie's host: the default scenario's, and four time slots (`uwbloc sim --slots 0`
# flies them without, as several Crazyflies range today: their exchanges collide).
host:
  slots: 4
  attitude:
    invert_pitch: true
    yaw_offset_deg: 3.0
