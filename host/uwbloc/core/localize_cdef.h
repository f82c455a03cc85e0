/* cffi declarations of anchor self-localization (firmware/common/include/uwbloc/
 * localize_engine.h, base_bridge.h); the anchor engine embeds the localize engine. */
#define LOCALIZE_NONE ...

enum localize_state {
	LOCALIZE_IDLE, LOCALIZE_ACK_SENDING, LOCALIZE_SETTLE, LOCALIZE_RANGING, LOCALIZE_GAP,
	LOCALIZE_REPORT_SENDING, LOCALIZE_DONE_SENDING, LOCALIZE_TOKEN_SENDING, LOCALIZE_WAIT_ACK, ...
};
enum localize_outcome {
	LOCALIZE_OUTCOME_NONE, LOCALIZE_OUTCOME_PASSED, LOCALIZE_OUTCOME_COMPLETE, LOCALIZE_OUTCOME_LOST, ...
};
struct localize_timing {
	uint32_t ranging_gap_us; uint32_t ack_timeout_us; uint8_t token_tries; uint8_t attempts_per_ranging;
};
struct localize_config { struct twr_initiator_config twr; struct localize_timing timing; };
struct localize_counters {
	uint32_t rangings; uint32_t failures; uint32_t reports; uint32_t tokens_taken;
	uint32_t tokens_sent; uint32_t duplicates; uint32_t ignored; uint32_t radio_errors;
};
struct localize_engine {
	struct localize_timing cfg; struct twr_initiator twr; enum localize_state state;
	enum localize_outcome outcome; struct proto_uwb_localize token; uint16_t sender;
	uint8_t last_session; bool completed; uint8_t self; uint8_t peer; uint16_t answered_mask;
	uint16_t missing_mask; uint16_t next; uint8_t next_index; uint8_t tries; uwbloc_time_us deadline;
	struct localize_counters count; ...;
};
void localize_config_default(struct localize_config *cfg, uint16_t address);
bool localize_token_valid(const struct proto_uwb_localize *token);
int localize_engine_init(struct localize_engine *le, const struct localize_config *cfg, struct radio radio);
int localize_engine_begin(struct localize_engine *le, const struct proto_uwb_localize *token, uwbloc_time_us now);
uwbloc_time_us localize_engine_on_frame(struct localize_engine *le, const uint8_t *frame, size_t len, uwbloc_time_us now);
uwbloc_time_us localize_engine_on_event(struct localize_engine *le, enum radio_event ev, uwbloc_time_us now);
bool localize_engine_active(const struct localize_engine *le);
bool localize_engine_owns_rx(const struct localize_engine *le);

/* base_bridge.h */
struct base_bridge_config { struct localize_config token; uint32_t silence_margin_us; };
struct base_bridge_counters {
	uint32_t uwb_rx; uint32_t forwarded; uint32_t ignored; uint32_t sink_errors; uint32_t sessions; uint32_t gave_up;
	uint32_t radio_errors;
};
struct base_bridge {
	uint32_t silence_margin_us; struct localize_engine token; uint8_t state; uint8_t session;
	uint8_t anchor_count; uint16_t heard_mask; uwbloc_time_us silence_us; uwbloc_time_us watchdog;
	uwbloc_time_us rx_retry; uwbloc_time_us deadline; struct base_bridge_counters count; ...;
};
void base_bridge_config_default(struct base_bridge_config *cfg);
int base_bridge_start(struct base_bridge *b, const struct proto_serial_start_localize *req, uwbloc_time_us now);
uwbloc_time_us base_bridge_on_event(struct base_bridge *b, enum radio_event ev, uwbloc_time_us now);
uwbloc_time_us base_bridge_deadline(const struct base_bridge *b);

/* The simulated base station's serial sink calls back into Python (localize_glue.c). */
extern "Python" int py_base_sink_send(void *, const uint8_t *, size_t);
int uwbloc_py_base_bridge_init(struct base_bridge *b, const struct base_bridge_config *cfg, struct radio radio, void *user);
