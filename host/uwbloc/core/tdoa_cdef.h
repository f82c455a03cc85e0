/* cffi declarations of the TDoA part of the core (firmware/common/include/uwbloc/tdoa_*.h). */
#define RADIO_TX_AT_GRID ...
#define TDOA_Q ...
#define TDOA_MAX_TDOA_Q ...
#define TDOA_CLOCK_MAX_INTERVAL ...
#define TDOA_ANCHOR_MAX_REMOTES ...
#define TDOA_TAG_MAX_ANCHORS ...
#define TDOA_MAX_SLOTS ...
#define TDOA_MAX_CYCLE_US ...

/* tdoa_clock.h */
enum tdoa_clock_result { TDOA_CLOCK_GOOD, TDOA_CLOCK_LEARNING, TDOA_CLOCK_OUTLIER, ... };
struct tdoa_clock { int64_t skew; uint16_t samples; uint8_t bucket; };
void tdoa_clock_reset(struct tdoa_clock *c);
enum tdoa_clock_result tdoa_clock_update(struct tdoa_clock *c, uint64_t remote, uint64_t local, uint32_t gate_ticks);
bool tdoa_clock_ready(const struct tdoa_clock *c);
int64_t tdoa_clock_to_local_q(const struct tdoa_clock *c, int64_t remote_q);
int32_t tdoa_clock_skew_ppb(const struct tdoa_clock *c);
uint32_t tdoa_interval32(uint32_t later, uint32_t earlier);
int64_t tdoa_mm_to_ticks_q(uint32_t mm);
int32_t tdoa_ticks_q_to_um(int64_t ticks_q);

/* tdoa_table.h */
struct tdoa_pair {
	bool used; uint8_t a; uint8_t b; int64_t sum_um; uint64_t sum_t_us; uint16_t count;
	uwbloc_time_us last_us; int32_t latched_um; uint16_t latched_count; uwbloc_time_us latched_t_us;
	uint32_t total; ...;
};
struct tdoa_table_counters { uint32_t added; uint32_t evicted_unread; uint32_t latches; };
struct tdoa_table {
	struct tdoa_pair pair[...]; uint8_t fresh[...]; uint8_t fresh_count; uint8_t latch_seq;
	uwbloc_time_us latch_us; struct tdoa_table_counters count; ...;
};
void tdoa_table_init(struct tdoa_table *t);
int tdoa_table_add(struct tdoa_table *t, uint8_t a, uint8_t b, int32_t tdoa_um, uwbloc_time_us now);
void tdoa_table_latch(struct tdoa_table *t, uwbloc_time_us now);

/* tdoa_app.h */
int tdoa_app_page(struct tdoa_table *t, uint8_t page, uint8_t *reply, size_t cap, uwbloc_time_us now);
int tdoa_app_handle(struct tdoa_table *t, const uint8_t *request, size_t len, uint8_t *reply, size_t cap, uwbloc_time_us now);

/* tdoa_anchor.h */
struct tdoa_anchor_config {
	uint16_t pan_id; uint16_t address; uint8_t anchor_id; uint8_t slot; uint8_t slot_count; uint16_t slot_us;
	uint16_t distance_gate_mm; uint16_t margin_us;
};
struct tdoa_anchor_remote {
	bool used; bool tx_valid; uint8_t id; uint8_t seq; uint8_t slot; uwb_ts rx_ts; uwb_ts tx_ts;
	uwbloc_time_us heard_us; int32_t dist_q8; uint16_t dist_samples; uint8_t dist_bucket;
};
enum tdoa_anchor_state { TDOA_ANCHOR_STARTING, TDOA_ANCHOR_LISTENING, TDOA_ANCHOR_SENDING, ... };
struct tdoa_anchor_counters {
	uint32_t sent; uint32_t late; uint32_t tx_errors; uint32_t heard; uint32_t distance_samples;
	uint32_t distance_outliers; uint32_t slot_conflicts; uint32_t id_conflicts; uint32_t stamp_changes; uint32_t ignored;
	uint32_t radio_errors;
};
struct tdoa_anchor {
	struct tdoa_anchor_config cfg; enum tdoa_anchor_state state; uint64_t slot_ticks; uint32_t cycle_us;
	uint8_t seq; bool sent_any; uwb_ts last_tx; bool tx_delay_known; uwb_ts tx_delay; bool plan_valid;
	uwb_ts plan_at; uwbloc_time_us deadline; uwbloc_time_us heard_us;
	struct tdoa_anchor_remote remote[...]; struct tdoa_anchor_counters count; ...;
};
int tdoa_anchor_init(struct tdoa_anchor *a, const struct tdoa_anchor_config *cfg, struct radio radio);
uwbloc_time_us tdoa_anchor_on_event(struct tdoa_anchor *a, enum radio_event ev, uwbloc_time_us now);
uint16_t tdoa_anchor_distance_mm(const struct tdoa_anchor *a, uint8_t id);

/* tdoa_tag.h */
struct tdoa_tag_config { uint16_t pan_id; uint32_t clock_gate_ticks; uint32_t max_excess_mm; };
struct tdoa_tag_anchor {
	bool used; bool tx_valid; uint8_t id; uint8_t seq; uwb_ts rx_ts; uwb_ts tx_ts; uwbloc_time_us heard_us;
	struct tdoa_clock clock; uint8_t dist_count; uint8_t dist_id[...]; uint16_t dist_mm[...];
	uint32_t packets; uint32_t tdoas;
};
struct tdoa_tag_counters {
	uint32_t frames; uint32_t ignored; uint32_t tdoas; uint32_t clock_outliers; uint32_t restarts;
	uint32_t reordered; uint32_t no_reference; uint32_t implausible; uint32_t radio_errors;
};
struct tdoa_tag {
	struct tdoa_tag_config cfg; struct tdoa_tag_anchor anchor[...]; struct tdoa_table table;
	struct tdoa_tag_counters count; ...;
};
int tdoa_tag_init(struct tdoa_tag *t, const struct tdoa_tag_config *cfg, struct radio radio);
uwbloc_time_us tdoa_tag_on_event(struct tdoa_tag *t, enum radio_event ev, uwbloc_time_us now);
int tdoa_tag_on_packet(struct tdoa_tag *t, const struct proto_uwb_tdoa *pkt, uwb_ts rx_ts, uwbloc_time_us now);

/* Radio ops with Python callbacks, delayed transmission included (tdoa_glue.c). */
extern "Python" int py_radio_tx_start_at(void *, const uint8_t *, size_t, unsigned, uint64_t);
const struct radio_ops *uwbloc_py_tdoa_radio_ops(void);

/* tag_node.h: the deck's two modes (TWR tag, TDoA listener) on one radio */
void tag_engine_suspend(struct tag_engine *tag);
struct tag_node_counters { uint32_t mode_changes; uint32_t radio_errors; };
struct tag_node { uint8_t mode; struct tag_engine twr; struct tdoa_tag tdoa; uwbloc_time_us tdoa_deadline; struct tag_node_counters count; };
int tag_node_init(struct tag_node *n, const struct tag_config *twr, const struct tdoa_tag_config *tdoa, struct radio radio);
uwbloc_time_us tag_node_on_event(struct tag_node *n, enum radio_event ev, uwbloc_time_us now);
int tag_node_set_mode(struct tag_node *n, uint8_t mode);
int tag_node_handle(struct tag_node *n, const struct attitude_sample *att, const uint8_t *request, size_t len, uint8_t *reply, size_t cap, uwbloc_time_us now, uwbloc_time_us *deadline);
int app_server_handle_node(struct tag_node *node, const struct attitude_sample *att, const uint8_t *request, size_t len, uint8_t *reply, size_t cap, uwbloc_time_us now);
