/* Runs the deck's TDoA listener (firmware/common/src/tdoa_tag.c, tdoa_clock.c, tdoa_table.c,
 * tdoa_app.c) on the Cortex-M4 over the anchor packets a tag received in a test room
 * (tdoa_vectors.h), printing what it makes of each and the app-channel pages the host would
 * poll, for the test to compare with the host build byte for byte. The clock model's 64-bit
 * products, shifts and divisions go through libgcc here, unlike on x86. */
#include <stdio.h>

#include "uwbloc/tdoa_app.h"
#include "uwbloc/tdoa_tag.h"
#include "tdoa_vectors.h"

/* The listener is driven with tdoa_tag_on_packet: its radio is never used. */
static int no_tx(void *u, const uint8_t *f, size_t n, unsigned fl) { (void)u; (void)f; (void)n; (void)fl; return 0; }
static int no_op(void *u) { (void)u; return 0; }
static int no_read(void *u, uint8_t *b, size_t n) { (void)u; (void)b; (void)n; return UWBLOC_ERR_STATE; }
static int no_ts(void *u, uwb_ts *ts) { (void)u; *ts = 0; return 0; }
static const struct radio_ops no_radio = {
	.tx_start = no_tx, .rx_start = no_op, .trx_off = no_op, .rx_read = no_read,
	.tx_timestamp = no_ts, .rx_timestamp = no_ts,
};

static struct tdoa_tag tag;

int main(void)
{
	const struct tdoa_tag_config cfg = {.pan_id = VECTOR_PAN};
	if (tdoa_tag_init(&tag, &cfg, (struct radio){.ops = &no_radio, .user = NULL}) != UWBLOC_OK)
		return 1;
	for (size_t i = 0; i < sizeof frames / sizeof frames[0]; i++) {
		const struct frame_vector *v = &frames[i];
		struct proto_uwb_tdoa pkt;
		int rc = proto_uwb_tdoa_decode(&pkt, v->frame, v->len);
		if (rc == UWBLOC_OK)
			rc = tdoa_tag_on_packet(&tag, &pkt, v->rx_ts, v->now_us);
		printf("P %u %d %lu\n", (unsigned)i, rc, (unsigned long)tag.count.tdoas);
		if (!v->poll_after)
			continue;
		uint8_t reply[32];
		for (uint8_t page = 0;; page++) { /* as the host polls: page 0 latches, then the rest */
			int n = tdoa_app_page(&tag.table, page, reply, sizeof reply, v->now_us);
			if (n < 0 || reply[0] != PROTO_APP_TYPE_TDOA)
				break;
			printf("A %u %u", (unsigned)i, (unsigned)page);
			for (int k = 0; k < n; k++)
				printf(" %02x", reply[k]);
			printf("\n");
			if ((unsigned)(page + 1u) * PROTO_TDOA_PER_PAGE >= tag.table.fresh_count)
				break;
		}
	}
	for (size_t i = 0; i < TDOA_TAG_MAX_ANCHORS; i++)
		if (tag.anchor[i].used)
			printf("S %u %ld %lu\n", (unsigned)tag.anchor[i].id, (long)tdoa_clock_skew_ppb(&tag.anchor[i].clock),
			       (unsigned long)tag.anchor[i].tdoas);
	printf("done\n");
	return 0;
}
