# uwbloc packet spec: the one source of every byte that crosses a link.
#
# `python protocol/generate.py` parses this file into one model (offsets, sizes, enums,
# fingerprints) and writes the C headers (firmware/common/include/uwbloc/proto/), the Python
# module (host/uwbloc/protocol/generated.py) and the golden vectors (protocol/golden_vectors.json).
# Bump `version` whenever a layout changes; the C core refuses to build against another version.
#
# Encoding rules (all links): little-endian integers, IEEE-754 binary32 floats, no padding,
# every message has a fixed size. A message is [link header][type byte][fields].
# Field attributes: const (written by the encoder, checked by the decoder), min/max (checked
# both ways), enum (value must be a member), flags (bits outside the set are invalid).

version: 6

constants:
  TICK_HZ: {value: 63897600000, doc: "DW1000 time base, 128 x 499.2 MHz (one tick = 15.650040 ps)"}
  TIMESTAMP_BITS: {value: 40, doc: "DW1000 timestamps wrap every 2^40 ticks (17.2074 s)"}
  SPEED_OF_LIGHT_MPS: {value: 299702547, doc: "radio propagation speed in air, Decawave's value"}
  MAX_ANCHORS: {value: 16, doc: "anchors one tag ranges, or one calibration run handles (ids are 0-255, not indices)"}
  DISTANCES_PER_PAGE: {value: 6, doc: "anchor entries in one app_distances reply"}
  STATS_PER_PAGE: {value: 2, doc: "anchor entries in one app_stats reply"}
  AGE_SATURATION_MS: {value: 255, doc: "distance_entry.age_ms saturates here (255 means this long or longer)"}
  PAN_ID: {value: 0xDECA, doc: "default 802.15.4 PAN id of an uwbloc network"}
  # The short-address plan: disjoint blocks, so no anchor id can collide with a tag, the base
  # station or broadcast (docs/radio.md). 0x0000-0x00FF and 0x0301-0xFFFD stay unused.
  ADDR_ANCHOR_BASE: {value: 0x0100, doc: "anchor n (0-255, as the Crazyflie numbers them) is ADDR_ANCHOR_BASE + n"}
  ADDR_TAG_BASE: {value: 0x0200, doc: "tag n is ADDR_TAG_BASE + n, n = the last byte of its Crazyradio address (0-255)"}
  ADDR_BASE_STATION: {value: 0x0300, doc: "short address of the base station"}
  ADDR_BROADCAST: {value: 0xFFFF, doc: "802.15.4 broadcast short address"}
  FRAME_CONTROL_DATA: {value: 0x8841, doc: "802.15.4 data frame, PAN id compression, 16-bit dst and src"}
  TDOA_REMOTES: {value: 8, doc: "other anchors' latest packets one TDoA anchor packet reports"}
  TDOA_PER_PAGE: {value: 4, doc: "TDoA pairs in one app_tdoa reply"}
  TDOA_PAIRS: {value: 16, doc: "TDoA pairs the tag's table holds"}
  # Time slots for two-way ranging by several Crazyflies (docs/multi-tag.md).
  MAX_SLOTS: {value: 16, doc: "time slots one TWR room can have (slot_count 0 = no slots: free ranging)"}
  SLOT_AUTO: {value: 0xFF, doc: "app_config_set.slot: the slot is the last byte of the Crazyradio address modulo slot_count"}
  PHASE_UNKNOWN: {value: 0xFFFFFFFF, doc: "a phase_us of a node that holds no slot schedule"}

# Engine parameters: one table for the deck app, the anchor image, the base station, the simulator
# and replay (PROTO_PARAM_* in C, PARAM_* in Python). Behaviour, not layout: outside the spec hash.
parameters:
  TAG_REPLY_TIMEOUT_US: {value: 2000, doc: "the tag waits this long for ANSWER, and again for REPORT (an anchor replies from its main loop)"}
  TAG_RANGING_GAP_US: {value: 500, doc: "idle time between two of the tag's rangings"}
  TAG_STALE_US: {value: 500000, doc: "a distance-table entry without a good ranging for this long is flagged STALE"}
  TAG_DEFAULT_ANCHORS: {value: 6, doc: "anchors 0 .. n-1 the deck ranges until the host configures it"}
  ANCHOR_FINAL_TIMEOUT_US: {value: 5000, doc: "an anchor waits this long for the FINAL after its ANSWER (a PING of any tag preempts the wait)"}
  LOCALIZE_REPLY_TIMEOUT_US: {value: 2000, doc: "self-localization: the initiating anchor waits this long for ANSWER and for REPORT"}
  LOCALIZE_RANGING_GAP_US: {value: 0, doc: "self-localization: idle time between two rangings (0: back to back)"}
  LOCALIZE_ACK_TIMEOUT_US: {value: 2000, doc: "wait for LOCALIZE_ACK before sending the token again"}
  LOCALIZE_TOKEN_TRIES: {value: 5, doc: "LOCALIZE transmissions before an anchor is skipped"}
  LOCALIZE_ATTEMPTS_PER_RANGING: {value: 3, doc: "a pair ends after rangings x this many attempts at most"}
  LOCALIZE_TX_TIMEOUT_US: {value: 5000, doc: "a transmission whose PACKET_SENT never comes is taken as sent after this long"}
  LOCALIZE_MCU_MARGIN_US: {value: 500, doc: "slack for the token sender's microcontroller between its ACK timeout and its next transmission"}
  BASE_SILENCE_MARGIN_US: {value: 500000, doc: "added to the longest healthy silence before the base station gives a session up"}
  RADIO_RETRY_US: {value: 1000, doc: "an engine whose radio refused to listen tries again after this long"}
  # TWR time slots (docs/multi-tag.md): a superframe of slot_count slots of TDMA_SLOT_US each;
  # phases are the PING's RMARKER within the superframe, in microseconds.
  TDMA_SLOT_US: {value: 8600, doc: "length of one time slot: six DS-TWR exchanges (a round of six anchors) at 6.8 Mbps with a 128-symbol preamble"}
  TDMA_GUARD_US: {value: 300, doc: "a tag's first PING RMARKER comes no earlier than this after its slot starts (preamble, sync error)"}
  TDMA_EXCHANGE_US: {value: 1300, doc: "budget of one exchange from the PING's RMARKER to the end of the REPORT: none starts later in its slot"}
  TDMA_REPLY_TIMEOUT_US: {value: 600, doc: "in its slot the tag waits at most this long for ANSWER and for REPORT (a lost frame must not eat the slot)"}
  TDMA_FINAL_CUTOFF_US: {value: 700, doc: "a tag sends no FINAL later than this before its slot ends (it gives the exchange up)"}
  TDMA_TOLERANCE_US: {value: 150, doc: "an anchor accepts a PING this far outside its slot's window (the tags' sync error)"}
  TDMA_ANCHOR_GAIN_SHIFT: {value: 3, doc: "an anchor moves its schedule by 1/2^this of a tag's disagreement per accepted PING"}
  TDMA_ANCHOR_DISPUTES: {value: 3, doc: "an anchor takes the tags' word over its schedule after this many PINGs in a row it refused that their senders placed in their slots"}
  TDMA_ANCHOR_HOLD_US: {value: 1000000, doc: "an anchor forgets its schedule after this long without an accepted slotted PING"}
  TDMA_TAG_HOLD_US: {value: 500000, doc: "a tag whose last ANSWER is older than this listens for the schedule again"}
  TDMA_TAG_LOST_RANGINGS: {value: 12, doc: "a tag listens for the schedule again after this many slotted rangings in a row without an ANSWER"}
  TDMA_DEFAULT_SLOTS: {value: 0, doc: "slot count of the deck until the host sets one (0: none; the deck listens at power-on and joins a room that runs slots)"}

# Error codes shared by the C core (negative return values) and Python (ProtocolError.code,
# the serial `error` message).
errors:
  OK: {value: 0, doc: "success"}
  SHORT: {value: -1, doc: "input shorter than the message"}
  LONG: {value: -2, doc: "input longer than the message"}
  TYPE: {value: -3, doc: "type byte names another message"}
  RANGE: {value: -4, doc: "a field value is out of its range, not an enum member, or not its constant"}
  NOSPACE: {value: -5, doc: "output buffer too small"}
  CRC: {value: -6, doc: "checksum mismatch"}
  FRAMING: {value: -7, doc: "malformed COBS frame"}
  ARG: {value: -8, doc: "invalid argument"}
  STATE: {value: -9, doc: "operation not allowed in the current state"}
  RADIO: {value: -10, doc: "the radio refused or failed an operation"}
  TIMEOUT: {value: -11, doc: "no answer in time"}
  OVERFLOW: {value: -12, doc: "an interval is too long for exact 64-bit TWR arithmetic"}
  HW: {value: -13, doc: "hardware did not respond as expected (e.g. wrong device id)"}

enums:
  uwb_type:
    doc: "payload type of an UWB frame; a reply has type = request type + 1 (seed 2.1.1)"
    values: {PING: 1, ANSWER: 2, FINAL: 3, REPORT: 4, LOCALIZE: 16, LOCALIZE_ACK: 17, ANCHOR_RANGE: 18, LOCALIZE_DONE: 19, TDOA: 32}
  app_type:
    doc: "first byte of a Crazyradio app-channel packet"
    values: {POLL: 0x01, CONFIG_SET: 0x02, DISTANCES: 0x81, ATTITUDE: 0x82, STATS: 0x83, CONFIG: 0x84, TDOA: 0x85, ERROR: 0xEE}
  poll_kind:
    doc: "what a poll request asks for"
    values: {DISTANCES: 1, ATTITUDE: 2, STATS: 3, CONFIG: 4, TDOA: 5}
  tag_mode:
    doc: "what the Crazyflie's radio does: two-way ranging with the anchors, or listening to TDoA anchors (docs/tdoa.md)"
    values: {TWR: 0, TDOA: 1}
  serial_type:
    doc: "first byte of a base-station serial frame (inside COBS, before the CRC)"
    values: {START_LOCALIZE: 0x01, STATUS_REQUEST: 0x02, ANCHOR_RANGE: 0x81, LOCALIZE_DONE: 0x82, STATUS: 0x83, ERROR: 0xEE}
  base_state:
    doc: "state of the base station"
    values: {IDLE: 0, LOCALIZING: 1, FAULT: 2}
  localize_end:
    doc: "what a serial_localize_done reports"
    values: {TURN: 0, COMPLETE: 1, GAVE_UP: 2}

flags:
  dist_flag:
    doc: "status of one anchor's entry in the onboard distance table"
    bits:
      VALID: {value: 0x01, doc: "the entry holds a distance (some ranging has succeeded)"}
      FRESH: {value: 0x02, doc: "a ranging succeeded that no reply the host acknowledged (app_poll.seen_seq) carried yet"}
      REPLACED: {value: 0x04, doc: "the latest ranging failed; the value is the last valid one (seed 5.3.2)"}
      CORRECTED: {value: 0x08, doc: "the latest value was limited by the eq. 5.2 threshold correction"}
      STALE: {value: 0x10, doc: "no successful ranging within the table's stale time"}
  tdoa_flag:
    doc: "state of a TDoA anchor, in each of its packets"
    bits:
      TX_TIME: {value: 0x01, doc: "tx_time is this packet's transmit time (clear in an anchor's first packets)"}
      SYNCED: {value: 0x02, doc: "the anchor took its slot from another anchor's packet in the last cycle"}

links:
  uwb:
    doc: "IEEE 802.15.4 data frames between DW1000 radios; the radio appends a 2-byte FCS (CRC-16/KERMIT)"
    max_size: 125   # 127-byte PHY payload minus the FCS
    header: mac_header
    discriminator: {name: type, type: u8, enum: uwb_type}
    trailer: {name: fcs, size: 2, crc: kermit, doc: "appended and checked by the radio, not by the encoders"}
  app:
    doc: "Crazyradio app channel (CRTP port 13, channel 2): at most 30 data bytes per packet"
    max_size: 30
    discriminator: {name: type, type: u8, enum: app_type}
  serial:
    doc: "base station <-> host over USB serial: COBS frame of [type][fields][crc16 LE], 0x00 terminated"
    max_size: 64
    discriminator: {name: type, type: u8, enum: serial_type}
    trailer: {name: crc, size: 2, crc: crc-ccitt-false, doc: "CRC-16/CCITT-FALSE over type, fields and the message's crc_extra byte"}

structs:
  mac_header:
    doc: "802.15.4 MAC header with 16-bit addresses and PAN id compression"
    fields:
      - {name: frame_control, type: u16, const: 0x8841}
      - {name: seq, type: u8, doc: "ranging sequence number; replies echo it"}
      - {name: pan_id, type: u16}
      - {name: dst, type: u16}
      - {name: src, type: u16}
  distance_entry:
    fields:
      - {name: distance_mm, type: u16, doc: "0 = no value yet; saturates at 65535"}
      - {name: flags, type: u8, flags: dist_flag}
      - {name: age_ms, type: u8, max: AGE_SATURATION_MS, doc: "time since this anchor's last successful ranging, saturating"}
  tdoa_remote:
    doc: "what a TDoA anchor heard of another anchor's latest packet"
    fields:
      - {name: anchor, type: u8, doc: "the other anchor's id"}
      - {name: seq, type: u8, doc: "sequence number of its latest packet heard"}
      - {name: rx_time, type: u32, doc: "receive time of that packet, low 32 bits of this anchor's clock"}
      - {name: distance_mm, type: u16, doc: "this anchor's filtered distance to it (0 = not measured yet)"}
  tdoa_entry:
    fields:
      - {name: anchor_a, type: u8}
      - {name: anchor_b, type: u8}
      - {name: tdoa_mm, type: i16, doc: "mean of distance to anchor_b minus distance to anchor_a, saturating"}
      - {name: count, type: u8, doc: "TDoA measurements in the mean (new since the previous latch), saturating"}
      - {name: age_ms, type: u8, max: AGE_SATURATION_MS, doc: "age of the mean's measurement time when this page was sent, saturating"}
  stats_entry:
    fields:
      - {name: anchor_id, type: u8, doc: "entries past anchor_total are unused (all zero)"}
      - {name: rangings, type: u32, doc: "ranging attempts"}
      - {name: failures, type: u32, doc: "failed rangings (bad readings, replaced by the last value)"}
      - {name: corrections, type: u32, doc: "readings limited by the eq. 5.2 correction"}

messages:
  # --- UWB: double-sided two-way ranging (seed 2.1.1, fig. 2.1, 2.2)
  - name: uwb_ping
    link: uwb
    id: PING
    doc: "tag -> anchor: starts a ranging (tag stamps T1, anchor T2)"
    fields:
      - {name: slot, type: u8, doc: "the tag's time slot (below slot_count; 0 without slots)"}
      - {name: slot_count, type: u8, max: MAX_SLOTS, doc: "slots of the tag's superframe; 0: no slots (an anchor holding a schedule ignores the PING)"}
      - {name: phase_us, type: u32, doc: "where the tag believes this PING's RMARKER falls in the superframe; PHASE_UNKNOWN while it has no schedule"}
  - name: uwb_answer
    link: uwb
    id: ANSWER
    doc: "anchor -> tag (anchor stamps T3, tag T4)"
    fields:
      - {name: slot_count, type: u8, max: MAX_SLOTS, doc: "slots of the anchor's schedule; 0: the PING had no slots"}
      - {name: phase_us, type: u32, doc: "where the PING's RMARKER fell in the anchor's superframe; PHASE_UNKNOWN without slots"}
  - {name: uwb_final, link: uwb, id: FINAL, doc: "tag -> anchor (tag stamps T5, anchor T6)", fields: []}
  - name: uwb_report
    link: uwb
    id: REPORT
    doc: "anchor -> tag: the anchor's two intervals (seed fig. 2.1b)"
    fields:
      - {name: treply1, type: u64, doc: "T3 - T2 in ticks (mod 2^40)"}
      - {name: tround2, type: u64, doc: "T6 - T3 in ticks (mod 2^40)"}
  # --- UWB: anchor self-localization (seed 4.3.2)
  - name: uwb_localize
    link: uwb
    id: LOCALIZE
    doc: "token: the receiving anchor ranges every other anchor of the list, then passes the token on"
    fields:
      - {name: session, type: u8}
      - {name: rangings, type: u8, min: 1, doc: "rangings per anchor pair"}
      - {name: anchor_count, type: u8, min: 1, max: MAX_ANCHORS}
      - {name: anchor_ids, type: u8, count: MAX_ANCHORS, doc: "the anchors taking part, strictly ascending; the first anchor_count are used"}
      - {name: done_mask, type: u16, doc: "bit i: anchor_ids[i] already held the token"}
      - {name: skipped_mask, type: u16, doc: "bit i: anchor_ids[i] did not take the token (no LOCALIZE_ACK after the retries)"}
      - {name: base_addr, type: u16, doc: "where distance reports go, and where the token returns at the end"}
      - {name: pair_timeout_ms, type: u16, min: 1, doc: "give up on a pair after this long without a good ranging (the host's setting)"}
  - {name: uwb_localize_ack, link: uwb, id: LOCALIZE_ACK, doc: "anchor -> sender of the token: token taken", fields: [{name: session, type: u8}]}
  - name: uwb_anchor_range
    link: uwb
    id: ANCHOR_RANGE
    doc: "anchor -> base station: one anchor-to-anchor ranging"
    fields:
      - {name: session, type: u8}
      - {name: initiator, type: u8, doc: "anchor id"}
      - {name: responder, type: u8, doc: "anchor id"}
      - {name: index, type: u8, doc: "ranging number within the pair"}
      - {name: distance_mm, type: i32, doc: "0 = failed ranging"}
  - name: uwb_localize_done
    link: uwb
    id: LOCALIZE_DONE
    doc: "anchor -> base station: this anchor finished its turn"
    fields:
      - {name: session, type: u8}
      - {name: anchor, type: u8, doc: "anchor id"}
      - {name: answered_mask, type: u16, doc: "bit i: the token's anchor_ids[i] answered at least one ranging"}
      - {name: missing_mask, type: u16, doc: "bit i: the token's anchor_ids[i] never answered"}
  # --- UWB: TDoA (docs/tdoa.md): anchors broadcast in turn, tags only listen
  - name: uwb_tdoa
    link: uwb
    id: TDOA
    doc: "anchor -> everyone (dst broadcast, mac seq = this anchor's packet number): one TDoA slot"
    fields:
      - {name: anchor, type: u8, doc: "anchor id (0-255), independent of the 802.15.4 address"}
      - {name: flags, type: u8, flags: tdoa_flag}
      - {name: slot, type: u8, doc: "this anchor's slot in the cycle"}
      - {name: slot_count, type: u8, min: 1, doc: "slots per cycle"}
      - {name: slot_us, type: u16, min: 1, doc: "slot length"}
      - {name: tx_time, type: u64, max: 0xFFFFFFFFFF, doc: "transmit time (RMARKER) of this packet, 40-bit clock of the anchor"}
      - {name: remote_count, type: u8, max: 8, doc: "entries of remotes in use, most recently heard first"}
      - {name: remotes, type: tdoa_remote, count: 8}
  # --- App channel, host <-> Crazyflie (seed 4.1.1)
  - name: app_poll
    link: app
    id: POLL
    doc: "host -> Crazyflie: ask for one reply"
    fields:
      - {name: what, type: u8, enum: poll_kind}
      - {name: page, type: u8, doc: "page of a paged reply (distances, stats)"}
      - {name: seen_seq, type: u8, doc: "distances: seq of the last reply of this page the host received; FRESH clears only for readings that reply carried"}
  - name: app_distances
    link: app
    id: DISTANCES
    doc: "Crazyflie -> host: one page of the onboard distance table"
    fields:
      - {name: seq, type: u8, doc: "counts completed rangings (mod 256): unchanged means no new data"}
      - {name: page, type: u8}
      - {name: anchor_total, type: u8, max: MAX_ANCHORS, doc: "anchors configured; pages = ceil(total / DISTANCES_PER_PAGE)"}
      - {name: newest_age_ms, type: u16, doc: "age of the newest reading in the table, saturating"}
      - {name: entries, type: distance_entry, count: DISTANCES_PER_PAGE, doc: "the anchors of this page, in configured order"}
  - name: app_attitude
    link: app
    id: ATTITUDE
    doc: "Crazyflie -> host: onboard attitude estimate (seed 5.2.2: pitch sign inverted onboard)"
    fields:
      - {name: seq, type: u16}
      - {name: t_ms, type: u32, doc: "onboard time of the estimate"}
      - {name: roll_deg, type: f32}
      - {name: pitch_deg, type: f32}
      - {name: yaw_deg, type: f32}
  - name: app_stats
    link: app
    id: STATS
    doc: "Crazyflie -> host: ranging statistics, two anchors per page"
    fields:
      - {name: page, type: u8}
      - {name: anchor_total, type: u8, max: MAX_ANCHORS}
      - {name: entries, type: stats_entry, count: STATS_PER_PAGE}
  - name: app_config_set
    link: app
    id: CONFIG_SET
    doc: "host -> Crazyflie: anchors to range, the onboard eq. 5.2 settings, the time slot and the mode (TWR or TDoA); answered by app_config"
    fields: &app_config_fields
      - {name: anchor_count, type: u8, min: 1, max: MAX_ANCHORS}
      - {name: anchor_ids, type: u8, count: MAX_ANCHORS, doc: "anchor ids 0-255 in ranging order, no repeats; the first anchor_count are used"}
      - {name: threshold_mm, type: u16, doc: "eq. 5.2 delta-d; 0 disables the onboard correction"}
      - {name: rho_permille, type: u16, max: 1000, doc: "eq. 5.2 rho in 1/1000"}
      - {name: slot_count, type: u8, max: MAX_SLOTS, doc: "TWR time slots of the room; 0: no slots"}
      - {name: slot, type: u8, doc: "this Crazyflie's slot, below slot_count (0 without slots); config_set: SLOT_AUTO takes it from the radio address"}
      - {name: proto_version, type: u16, doc: "spec version of the sender"}
      - {name: mode, type: u8, enum: tag_mode, doc: "TWR: range the anchors (distances pages); TDOA: listen (TDoA pages); the anchors, eq. 5.2 and slot settings are kept for TWR either way"}
  - name: app_config
    link: app
    id: CONFIG
    doc: "Crazyflie -> host: the configuration in force"
    fields: *app_config_fields
  - name: app_tdoa
    link: app
    id: TDOA
    doc: "Crazyflie -> host: one page of the latched TDoA table; a poll of page 0 latches it"
    fields:
      - {name: latch, type: u8, doc: "counts latches (mod 256): every page of one latch has the same value"}
      - {name: page, type: u8}
      - {name: fresh_total, type: u8, max: 16, doc: "pairs with new measurements in this latch; pages = ceil(total / 4)"}
      - {name: entries, type: tdoa_entry, count: 4, doc: "fresh pairs page*4 .. page*4+3 of the latch"}
  - name: app_error
    link: app
    id: ERROR
    doc: "Crazyflie -> host: a request was refused"
    fields:
      - {name: code, type: i16, doc: "an `errors` code"}
      - {name: request_type, type: u8}
  # --- Serial, host <-> base station (seed 4.3.2)
  - name: serial_start_localize
    link: serial
    id: START_LOCALIZE
    doc: "host -> base: start anchor self-localization"
    fields:
      - {name: session, type: u8}
      - {name: rangings, type: u8, min: 1, doc: "rangings per anchor pair"}
      - {name: anchor_count, type: u8, min: 1, max: MAX_ANCHORS}
      - {name: anchor_ids, type: u8, count: MAX_ANCHORS, doc: "strictly ascending (the token's order); the first anchor_count are used"}
      - {name: pair_timeout_ms, type: u16, min: 1, doc: "give up on a silent anchor after this long"}
  - {name: serial_status_request, link: serial, id: STATUS_REQUEST, doc: "host -> base: ask for a status frame", fields: []}
  - name: serial_anchor_range
    link: serial
    id: ANCHOR_RANGE
    doc: "base -> host: one anchor-to-anchor ranging, forwarded"
    fields:
      - {name: session, type: u8}
      - {name: initiator, type: u8, doc: "anchor id"}
      - {name: responder, type: u8, doc: "anchor id"}
      - {name: index, type: u8}
      - {name: distance_mm, type: i32, doc: "0 = failed ranging"}
  - name: serial_localize_done
    link: serial
    id: LOCALIZE_DONE
    doc: "base -> host: an anchor finished its turn (TURN), or the whole sequence is over (COMPLETE, GAVE_UP)"
    fields:
      - {name: session, type: u8}
      - {name: anchor, type: u8, doc: "the anchor whose turn ended (COMPLETE: the last holder; GAVE_UP: 0, no anchor)"}
      - {name: answered_mask, type: u16, doc: "bit i: the request's anchor_ids[i] answered (final: held the token)"}
      - {name: missing_mask, type: u16, doc: "bit i: the request's anchor_ids[i] never answered (final: never held it)"}
      - {name: end, type: u8, enum: localize_end}
  - name: serial_status
    link: serial
    id: STATUS
    doc: "base -> host: health of the base station"
    fields:
      - {name: state, type: u8, enum: base_state}
      - {name: proto_version, type: u16}
      - {name: spec_hash, type: u32}
      - {name: uptime_ms, type: u32}
      - {name: uwb_rx, type: u32}
      - {name: uwb_tx, type: u32}
      - {name: serial_errors, type: u32, doc: "frames dropped for framing or CRC errors"}
  - name: serial_error
    link: serial
    id: ERROR
    doc: "base -> host: a request failed"
    fields:
      - {name: code, type: i16}
      - {name: request_type, type: u8}
