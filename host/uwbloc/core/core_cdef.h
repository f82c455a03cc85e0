/* cffi declarations of the portable core's engines (firmware/common/include/uwbloc/*.h).
 * API mode: the compiler checks these against the real headers; `...` lets it fill in
 * members Python does not touch. */
typedef uint64_t uwbloc_time_us;
typedef uint64_t uwb_ts;
#define UWBLOC_NEVER ...
#define UWB_TS_MASK ...
#define TWR_MAX_INTERVAL ...
#define TWR_MAX_ANTENNA_DELAY ...

enum radio_event {
	RADIO_EVENT_INIT, RADIO_EVENT_TIMEOUT, RADIO_EVENT_PACKET_RECEIVED,
	RADIO_EVENT_PACKET_SENT, RADIO_EVENT_RX_TIMEOUT, RADIO_EVENT_RX_FAILED, ...
};
enum radio_tx_flags { RADIO_TX_RX_AFTER, ... };

struct radio_ops { ...; };
struct radio { const struct radio_ops *ops; void *user; };

/* twr.h */
struct twr_intervals { uint64_t round1; uint64_t reply1; uint64_t round2; uint64_t reply2; };
uint64_t twr_interval(uwb_ts later, uwb_ts earlier);
int twr_distance_mm(const struct twr_intervals *iv, int32_t antenna_delay_ticks, int32_t *distance_mm);
int64_t twr_ticks_to_mm(int64_t ticks);

/* dist_table.h */
struct dist_table_config { uint16_t threshold_mm; uint16_t rho_permille; uint32_t stale_us; };
struct dist_entry {
	uint8_t anchor_id; uint8_t flags; bool reported; uint8_t reported_seq; int32_t value_mm;
	uwbloc_time_us success_us; uint32_t rangings; uint32_t failures; uint32_t corrections; ...;
};
struct dist_table {
	struct dist_table_config cfg; uint8_t count; uint8_t seq; uwbloc_time_us newest_us;
	struct dist_entry entry[...]; ...;
};
int dist_table_init(struct dist_table *t, const struct dist_table_config *cfg, const uint8_t *anchor_ids, size_t count);
int dist_table_update(struct dist_table *t, size_t index, int32_t measured_mm, uwbloc_time_us now);
uint8_t dist_table_flags(const struct dist_table *t, size_t index, uwbloc_time_us now);
uint32_t dist_table_age_ms(const struct dist_table *t, size_t index, uwbloc_time_us now, uint32_t cap);
void dist_table_reported(struct dist_table *t, size_t first, size_t count, uint8_t seq);
void dist_table_seen(struct dist_table *t, size_t first, size_t count, uint8_t seen_seq);

/* tdma.h */
struct tdma_window { uint32_t first_us; uint32_t last_us; };
struct tdma_claim { uint8_t slot; uint8_t slot_count; uint32_t phase_us; };
struct tdma_schedule { bool valid; uint8_t slot_count; uwb_ts origin; uint64_t frame_ticks; uwbloc_time_us accepted_us; uint8_t disputes; };
enum tdma_verdict { TDMA_VERDICT_FREE, TDMA_VERDICT_ANSWER, TDMA_VERDICT_REFUSE, ... };
enum tdma_tag_state { TDMA_TAG_OFF, TDMA_TAG_LISTEN, TDMA_TAG_HEARD, TDMA_TAG_SYNCED, ... };
struct tdma_tag {
	uint8_t slot; uint8_t slot_count; uint8_t address_slot; bool follow; enum tdma_tag_state state;
	uwbloc_time_us sample_us; uint32_t sample_phase_us;
	uwbloc_time_us synced_us; uint8_t misses; uint32_t tx_lag_us; uwbloc_time_us listen_until_us; ...;
};
struct tdma_window tdma_window_of(uint8_t slot);
uint32_t tdma_frame_us(uint8_t slot_count);
enum tdma_verdict tdma_schedule_judge(struct tdma_schedule *s, const struct tdma_claim *ping, uwb_ts rx_ts, uwbloc_time_us now, uint32_t *phase_us);
int tdma_tag_init(struct tdma_tag *t, uint8_t slot, uint8_t slot_count, bool follow, uint8_t address_slot, uint32_t seed);
bool tdma_tag_listening(const struct tdma_tag *t, uwbloc_time_us now);
uwbloc_time_us tdma_tag_next_start(struct tdma_tag *t, uwbloc_time_us now);
struct tdma_claim tdma_tag_claim(const struct tdma_tag *t, uwbloc_time_us now);
uwbloc_time_us tdma_tag_final_cutoff(const struct tdma_tag *t, uwbloc_time_us started_us);
void tdma_tag_ping_sent(struct tdma_tag *t, uwbloc_time_us lag_us);
void tdma_tag_exchange_done(struct tdma_tag *t, const struct tdma_claim *answer, uwbloc_time_us started_us, uwbloc_time_us now);
void tdma_tag_overheard(struct tdma_tag *t, const uint8_t *frame, size_t len, uwbloc_time_us now);

/* twr_initiator.h */
enum twr_initiator_state {
	TWR_INIT_IDLE, TWR_INIT_PING_SENDING, TWR_INIT_WAIT_ANSWER, TWR_INIT_FINAL_SENDING,
	TWR_INIT_WAIT_REPORT, TWR_INIT_DONE, ...
};
struct twr_initiator_config { uint16_t pan_id; uint16_t address; uint32_t reply_timeout_us; int32_t antenna_delay_ticks; };
struct twr_initiator {
	struct twr_initiator_config cfg; enum twr_initiator_state state; uint16_t target; uint8_t seq;
	uwb_ts t1; uwb_ts t4; uwb_ts t5; uwbloc_time_us deadline; struct tdma_claim claim; uwbloc_time_us started_us;
	bool answered; struct tdma_claim answer; int32_t distance_mm; int result; ...;
};
int twr_initiator_init(struct twr_initiator *in, const struct twr_initiator_config *cfg, struct radio radio);
uwbloc_time_us twr_initiator_start(struct twr_initiator *in, uint16_t target, uwbloc_time_us now);
uwbloc_time_us twr_initiator_on_event(struct twr_initiator *in, enum radio_event ev, uwbloc_time_us now);
void twr_initiator_abort(struct twr_initiator *in);

/* tag_engine.h */
struct tag_config {
	struct twr_initiator_config twr; struct dist_table_config table; uint32_t ranging_gap_us;
	uint8_t slot_count; uint8_t slot; bool follow_room; uint8_t anchor_count; uint8_t anchor_ids[...];
};
struct tag_ranging { uint8_t anchor_id; int32_t distance_mm; int result; };
struct tag_engine {
	struct twr_initiator twr; struct dist_table table; struct tdma_tag tdma; uint32_t ranging_gap_us;
	uint32_t reply_timeout_us; uint8_t current;
	bool ranging; bool listening; uwbloc_time_us next_start; uwbloc_time_us final_cutoff; struct tag_ranging last; ...;
};
void tag_config_default(struct tag_config *cfg, uint8_t slot);
int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio);
uwbloc_time_us tag_engine_on_event(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now);
int tag_engine_configure(struct tag_engine *tag, const uint8_t *anchor_ids, size_t count, uint16_t threshold_mm, uint16_t rho_permille);
int tag_engine_set_slots(struct tag_engine *tag, uint8_t slot, uint8_t slot_count);
int tag_engine_check_slots(uint8_t slot, uint8_t slot_count);

/* anchor_engine.h */
enum anchor_state { ANCHOR_LISTEN, ANCHOR_ANSWER_SENDING, ANCHOR_WAIT_FINAL, ANCHOR_REPORT_SENDING, ... };
struct anchor_config { uint32_t final_timeout_us; struct localize_config localize; };
struct anchor_counters { uint32_t pings; uint32_t reports; uint32_t timeouts; uint32_t ignored; uint32_t radio_errors; uint32_t out_of_slot; };
struct anchor_engine {
	uint32_t final_timeout_us; enum anchor_state state; bool rx_down; uint16_t peer; uint8_t seq;
	uwbloc_time_us deadline; struct anchor_counters count; struct tdma_schedule tdma; struct localize_engine localize; ...;
};
void anchor_config_default(struct anchor_config *cfg, uint8_t id);
int anchor_engine_init(struct anchor_engine *a, const struct anchor_config *cfg, struct radio radio);
uwbloc_time_us anchor_engine_on_event(struct anchor_engine *a, enum radio_event ev, uwbloc_time_us now);

/* app_server.h */
struct attitude_sample { uint16_t seq; uint32_t t_ms; float roll_deg; float pitch_deg; float yaw_deg; };
int app_server_handle(struct tag_engine *tag, const struct attitude_sample *att, const uint8_t *request, size_t len, uint8_t *reply, size_t cap, uwbloc_time_us now);

/* address.h: the short-address plan */
uint16_t address_anchor_of(uint8_t id);
uint16_t address_tag_of(uint8_t slot);
bool address_anchor_id(uint16_t address, uint8_t *id);

/* Radios in Python (engines.RadioPort: the tests' radios, NullRadio): the ops call back into
   Python (core_glue.c). The simulator's radios are C ops of their own (simradio_cdef.h). */
extern "Python" int py_radio_tx_start(void *, const uint8_t *, size_t, unsigned);
extern "Python" int py_radio_rx_start(void *);
extern "Python" int py_radio_trx_off(void *);
extern "Python" int py_radio_rx_read(void *, uint8_t *, size_t);
extern "Python" int py_radio_tx_timestamp(void *, uwb_ts *);
extern "Python" int py_radio_rx_timestamp(void *, uwb_ts *);
const struct radio_ops *uwbloc_py_radio_ops(void);
