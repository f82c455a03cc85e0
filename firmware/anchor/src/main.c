/* uwbloc anchor firmware for a NUCLEO-F401RE with a DWM1000 (pins in board.h).
 *
 * ROLE=anchor (default): the core's anchor engine answers the tags' DS-TWR exchanges.
 * ROLE=base: the base station (base_station.h) runs self-localization sequences for the host.
 * ROLE=tdoa: a TDoA anchor (tdoa_station.h) broadcasts in its slot for listening Crazyflies.
 * All answer the host's STATUS_REQUEST on the serial link.
 *
 * One event loop, no RTOS: DW1000 interrupts are noted by the EXTI handler and serviced here
 * (the SPI reads they need would be too slow in an ISR), then the engine's deadline, then the
 * serial link, then sleep until the next interrupt (SysTick wakes it every millisecond), unless
 * the deadline is nearer than that: then the loop keeps going, so a deadline is met to the
 * microsecond (the TDoA anchor's fall within a slot). */
#include "base_station.h"
#include "board.h"
#include "clock.h"
#include "dw_port.h"
#include "host_link.h"
#include "stm32f401.h"
#include "usart.h"

#include "tdoa_station.h"

#include "uwbloc/address.h"
#include "uwbloc/anchor_engine.h"
#include "uwbloc/proto/proto_serial.h"

#ifndef UWBLOC_ROLE_BASE
#define UWBLOC_ROLE_BASE 0
#endif
#ifndef UWBLOC_ROLE_TDOA
#define UWBLOC_ROLE_TDOA 0
#endif
#if UWBLOC_ROLE_BASE && UWBLOC_ROLE_TDOA
#error "one role per image: ROLE=anchor, base or tdoa"
#endif
/* make ADDR=n: a fixed anchor id instead of the DIP switches. */
#if defined(UWBLOC_ANCHOR_ADDR) && (UWBLOC_ANCHOR_ADDR < 0 || UWBLOC_ANCHOR_ADDR > 255)
#error "ADDR must be an anchor id, 0..255"
#endif

/* A DW1000 that does not come up is initialised again after this long. */
#define RADIO_INIT_RETRY_US 1000000u

static struct {
	struct dw1000_dev dw;
	struct host_link link;
#if UWBLOC_ROLE_BASE
	struct base_station base;
#elif UWBLOC_ROLE_TDOA
	struct tdoa_anchor tdoa;
#else
	struct anchor_engine anchor;
#endif
	uwbloc_time_us deadline;  /* the engine's (anchor or bridge), UWBLOC_NEVER if none */
	uwbloc_time_us retry_at;  /* next radio initialisation attempt while it fails */
	uint8_t id;               /* the anchor id (ROLE=anchor, ROLE=tdoa) */
	uint16_t address;
	bool radio_ok;
} app;

static void radio_dispatch(enum radio_event ev, uwbloc_time_us now)
{
#if UWBLOC_ROLE_BASE
	app.deadline = base_bridge_on_event(&app.base.bridge, ev, now);
#elif UWBLOC_ROLE_TDOA
	app.deadline = tdoa_anchor_on_event(&app.tdoa, ev, now);
#else
	app.deadline = anchor_engine_on_event(&app.anchor, ev, now);
#endif
}

static void radio_start(uwbloc_time_us now)
{
	struct dw1000_config cfg;
	dw1000_config_default(&cfg);
	cfg.pan_id = PROTO_PAN_ID;
	cfg.short_addr = app.address;
	app.radio_ok = dw1000_init(&app.dw, dw_port_ops(), NULL, &cfg) == UWBLOC_OK;
	if (!app.radio_ok) {
		app.retry_at = now + RADIO_INIT_RETRY_US;
		return;
	}
#if UWBLOC_ROLE_BASE
	app.radio_ok = base_station_init(&app.base, &app.dw, &app.link, now) == UWBLOC_OK;
	if (app.radio_ok)
		app.deadline = base_bridge_deadline(&app.base.bridge);
#elif UWBLOC_ROLE_TDOA
	/* A slot outside the build's cycle fails here, and again at every retry: FAULT. */
	app.radio_ok = tdoa_station_init(&app.tdoa, &app.dw, app.id) == UWBLOC_OK;
	if (app.radio_ok)
		radio_dispatch(RADIO_EVENT_INIT, clock_now_us());
#else
	struct anchor_config acfg;
	anchor_config_default(&acfg, app.id);
	app.radio_ok = anchor_engine_init(&app.anchor, &acfg, dw1000_radio(&app.dw)) == UWBLOC_OK;
	if (app.radio_ok)
		radio_dispatch(RADIO_EVENT_INIT, clock_now_us());
#endif
	if (!app.radio_ok)
		app.retry_at = now + RADIO_INIT_RETRY_US;
}

static void radio_service(void)
{
	/* The DW1000 holds IRQ high while an event is pending, and one edge may announce
	 * several: drain them all. */
	enum radio_event ev;
	int rc;
	while ((rc = dw1000_irq_handle(&app.dw, &ev)) > 0)
		radio_dispatch(ev, clock_now_us());
	if (rc < 0)
		app.dw.count.spi_errors++;
}

static void host_send_status(uwbloc_time_us now)
{
	struct proto_serial_status st = {
		.state = app.radio_ok ? PROTO_BASE_STATE_IDLE : PROTO_BASE_STATE_FAULT,
		.proto_version = PROTO_VERSION,
		.spec_hash = PROTO_SPEC_HASH,
		.uptime_ms = (uint32_t)(now / 1000u),
		.uwb_rx = app.dw.count.rx_frames,
		.uwb_tx = app.dw.count.tx_frames,
		.serial_errors = host_link_errors(&app.link),
	};
#if UWBLOC_ROLE_BASE
	if (app.radio_ok)
		st.state = app.base.bridge.state;
#endif
	uint8_t msg[PROTO_SERIAL_STATUS_SIZE];
	int n = proto_serial_status_encode(&st, msg, sizeof msg);
	if (n > 0)
		(void)host_link_send(&app.link, msg, (size_t)n);
}

static void host_service(uwbloc_time_us now)
{
	uint8_t msg[PROTO_SERIAL_LARGEST_SIZE];
	int n;
	while ((n = host_link_poll(&app.link, msg, sizeof msg)) > 0) {
		uint8_t type = msg[PROTO_SERIAL_TYPE_OFFSET];
		if (type == PROTO_SERIAL_TYPE_STATUS_REQUEST) {
			host_send_status(now);
			continue;
		}
#if UWBLOC_ROLE_BASE
		if (type == PROTO_SERIAL_TYPE_START_LOCALIZE) {
			struct proto_serial_start_localize req;
			int rc = proto_serial_start_localize_decode(&req, msg, (size_t)n);
			if (rc == UWBLOC_OK)
				rc = app.radio_ok ? base_bridge_start(&app.base.bridge, &req, now) : UWBLOC_ERR_STATE;
			if (rc < 0)
				(void)host_link_send_error(&app.link, rc, type);
			else
				app.deadline = base_bridge_deadline(&app.base.bridge);
			continue;
		}
#endif
		(void)host_link_send_error(&app.link, UWBLOC_ERR_TYPE, type);
	}
}

static void sleep_until_interrupt(uwbloc_time_us now)
{
	/* WFI with interrupts masked still wakes on a pending one, so nothing that arrives
	 * between the checks and the WFI is slept through. */
	uint32_t primask = irq_save();
	if (!board_dw_irq_level() && !usart_rx_ready() && app.deadline > now &&
	    app.deadline - now > CLOCK_TICK_US)
		cpu_wait_for_interrupt();
	irq_restore(primask);
}

int main(void)
{
	board_init();
#ifdef UWBLOC_ANCHOR_ADDR
	app.id = UWBLOC_ANCHOR_ADDR;
#else
	app.id = board_dip_address();
#endif
	app.address = UWBLOC_ROLE_BASE ? PROTO_ADDR_BASE_STATION : address_anchor_of(app.id);
	app.deadline = UWBLOC_NEVER;
	host_link_init(&app.link);
	radio_start(clock_now_us());

	for (;;) {
		uwbloc_time_us now = clock_now_us();
		if (app.radio_ok) {
			if (board_dw_irq_take() || board_dw_irq_level())
				radio_service();
			now = clock_now_us();
			if (now >= app.deadline) {
				app.deadline = UWBLOC_NEVER;
				radio_dispatch(RADIO_EVENT_TIMEOUT, now);
			}
		} else if (now >= app.retry_at) {
			radio_start(now);
		}
		host_service(now);
		sleep_until_interrupt(now);
	}
}
