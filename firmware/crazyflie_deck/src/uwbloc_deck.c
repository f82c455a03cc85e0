/* uwbloc on the Crazyflie: a deck driver for the Loco positioning deck (its DW1000 on the deck
 * SPI bus) and the app task that runs the core's tag node on it (the TWR tag engine, or the TDoA
 * listener when the host selects that mode) and answers the host's polls on the app channel
 * (seed 4.1.1).
 *
 * The stock Loco deck driver is switched off in app-config (CONFIG_DECK_LOCO is not set), so
 * this driver, registered for the same deck id, owns the radio. Pins as the stock driver's
 * default: chip select on IO_1, IRQ on RX1 (PC11, EXTI line 11), RSTn on TX1 (PC10).
 *
 * One task does everything, so the engines need no lock: it sleeps on a task notification
 * that the DW1000's interrupt gives, for at most a tick (1 ms), then services the radio, the
 * engine's deadline, the app channel and the settings changed through params. */
#include <string.h>

#ifdef UWBLOC_UPSTREAM_STUBS
#include "upstream_api.h"
#else
#define DEBUG_MODULE "UWBLOC"
#include "FreeRTOS.h"
#include "app.h"
#include "app_channel.h"
#include "config.h"
#include "configblock.h"
#include "debug.h"
#include "deck.h"
#include "log.h"
#include "param.h"
#include "stm32fxxx.h"
#include "task.h"
#include "usec_time.h"
#endif

#include "uwbloc/dw1000.h"
#include "uwbloc/tag_node.h"

/* The Loco deck's id in its one-wire memory, as the stock driver (locodeck.c) registers it. */
#define UWBLOC_DECK_VID 0xBC
#define UWBLOC_DECK_PID 0x06

#define UWBLOC_CS_PIN DECK_GPIO_IO1
#define UWBLOC_IRQ_PIN DECK_GPIO_RX1
#define UWBLOC_RESET_PIN DECK_GPIO_TX1

/* SPI clock: 1.3 MHz until the DW1000's PLL runs (it accepts 3 MHz), then 11.5 MHz (it accepts
 * 20 MHz; the deck API's next step up, 21 MHz, would be over). */
#define UWBLOC_SPI_SLOW SPI_BAUDRATE_2MHZ
#define UWBLOC_SPI_FAST SPI_BAUDRATE_12MHZ

/* Largest transaction: a 3-octet header and a 127-octet frame. The deck SPI uses DMA, which
 * cannot reach the CCM memory task stacks may live in, so the buffers are static. */
#define UWBLOC_SPI_BUF 132u

/* Timeouts, gap, stale time and the anchors ranged until the host sends an app_config_set all
 * come from the engine-parameter table (tag_config_default, PROTO_PARAM_TAG_*), the one the
 * simulator and replay use. */
#define UWBLOC_LOG_DISTANCES 8u

static struct {
	struct dw1000_dev dw;
	struct tag_node node; /* TWR tag and TDoA listener; TWR until the host sets mode TDOA */
	TaskHandle_t task;
	uint16_t spi_speed;
	bool radio_ok;
	uint8_t spi_tx[UWBLOC_SPI_BUF];
	uint8_t spi_rx[UWBLOC_SPI_BUF];
	uwbloc_time_us deadline;
	logVarId_t roll, pitch, yaw;
	uint16_t attitude_seq;
	/* written by the param task, applied by the app task */
	volatile bool settings_changed;
	uint16_t threshold_mm;
	uint16_t rho_permille;
	/* what the log variables show */
	struct {
		uint32_t rangings, failures, corrections;
		uint32_t rx_errors, rx_timeouts, spi_errors;
		uint32_t polls;
		uint16_t distance_mm[UWBLOC_LOG_DISTANCES];
		uint8_t seq;
		uint8_t anchors;
		uint8_t slot, slot_count, slot_state; /* TWR time slot: enum tdma_tag_state */
		uint8_t mode;                          /* PROTO_TAG_MODE_*: 0 TWR, 1 TDoA */
		uint32_t tdoas, tdoa_packets;          /* TDoA measurements; anchor packets heard */
	} stats;
} uwbloc; /* zero-initialised (.bss): the settings get their defaults in the deck init */

/* --- DW1000 SPI ops on the deck API */

static int uwbloc_spi(const uint8_t *header, size_t hlen, const uint8_t *tx, uint8_t *rx,
		      size_t len)
{
	if (hlen + len > UWBLOC_SPI_BUF)
		return UWBLOC_ERR_ARG;
	memcpy(uwbloc.spi_tx, header, hlen);
	if (tx != NULL)
		memcpy(uwbloc.spi_tx + hlen, tx, len);
	else
		memset(uwbloc.spi_tx + hlen, 0, len);
	spiBeginTransaction(uwbloc.spi_speed);
	digitalWrite(UWBLOC_CS_PIN, LOW);
	bool ok = spiExchange(hlen + len, uwbloc.spi_tx, uwbloc.spi_rx);
	digitalWrite(UWBLOC_CS_PIN, HIGH);
	spiEndTransaction();
	if (rx != NULL)
		memcpy(rx, uwbloc.spi_rx + hlen, len);
	return ok ? UWBLOC_OK : UWBLOC_ERR_RADIO;
}

static int uwbloc_spi_read(void *user, const uint8_t *header, size_t hlen, uint8_t *data, size_t len)
{
	(void)user;
	return uwbloc_spi(header, hlen, NULL, data, len);
}

static int uwbloc_spi_write(void *user, const uint8_t *header, size_t hlen, const uint8_t *data,
			    size_t len)
{
	(void)user;
	return uwbloc_spi(header, hlen, data, NULL, len);
}

static void uwbloc_spi_speed(void *user, enum dw1000_spi_speed speed)
{
	(void)user;
	uwbloc.spi_speed = speed == DW1000_SPI_FAST ? UWBLOC_SPI_FAST : UWBLOC_SPI_SLOW;
}

static void uwbloc_reset(void *user)
{
	(void)user;
	/* RSTn is pulled low and released, never driven high (the DW1000 drives it). */
	pinMode(UWBLOC_RESET_PIN, OUTPUT);
	digitalWrite(UWBLOC_RESET_PIN, LOW);
	vTaskDelay(M2T(1));
	pinMode(UWBLOC_RESET_PIN, INPUT);
}

static void uwbloc_delay_us(void *user, uint32_t us)
{
	(void)user;
	if (us >= 1000u) {
		vTaskDelay(M2T((us + 999u) / 1000u));
		return;
	}
	uint64_t end = usecTimestamp() + us;
	while (usecTimestamp() < end)
		;
}

static const struct dw1000_spi_ops uwbloc_spi_ops = {
	.read = uwbloc_spi_read,
	.write = uwbloc_spi_write,
	.set_speed = uwbloc_spi_speed,
	.reset = uwbloc_reset,
	.delay_us = uwbloc_delay_us,
};

/* --- deck driver */

void __attribute__((used)) EXTI11_Callback(void)
{
	/* Interrupt context: only wake the app task, which does the SPI work. */
	if (uwbloc.task == NULL)
		return;
	BaseType_t woken = pdFALSE;
	vTaskNotifyGiveFromISR(uwbloc.task, &woken);
	portYIELD_FROM_ISR(woken);
}

static void uwbloc_deck_init(DeckInfo *info)
{
	(void)info;
	uwbloc.threshold_mm = 0u;   /* no onboard eq. 5.2 correction until the host sets one */
	uwbloc.rho_permille = 1000u;
	spiBegin();
	pinMode(UWBLOC_CS_PIN, OUTPUT);
	digitalWrite(UWBLOC_CS_PIN, HIGH);
	pinMode(UWBLOC_IRQ_PIN, INPUT);

	/* One tag address per radio-address slot (the address's last byte), so Crazyflies on
	 * different radio addresses never share a UWB address; the TWR time slot, once the host
	 * sets a slot count (app_config_set), is that byte modulo the count unless it names one. */
	struct tag_config tcfg;
	tag_config_default(&tcfg, (uint8_t)(configblockGetRadioAddress() & 0xFFu));
	tcfg.table.threshold_mm = uwbloc.threshold_mm;
	tcfg.table.rho_permille = uwbloc.rho_permille;

	struct dw1000_config cfg;
	dw1000_config_default(&cfg);
	cfg.pan_id = tcfg.twr.pan_id;
	cfg.short_addr = tcfg.twr.address;
	int rc = dw1000_init(&uwbloc.dw, &uwbloc_spi_ops, NULL, &cfg);
	if (rc < 0) {
		DEBUG_PRINT("DW1000 init failed (%d)\n", rc);
		return;
	}

	const struct tdoa_tag_config dcfg = {.pan_id = tcfg.twr.pan_id}; /* the core's gates */
	rc = tag_node_init(&uwbloc.node, &tcfg, &dcfg, dw1000_radio(&uwbloc.dw));
	if (rc < 0) {
		DEBUG_PRINT("tag init failed (%d)\n", rc);
		return;
	}

	/* IRQ on rising edges of PC11 (the DW1000's IRQ is active high). */
	SYSCFG_EXTILineConfig(EXTI_PortSourceGPIOC, EXTI_PinSource11);
	EXTI_InitTypeDef exti = {
		.EXTI_Line = EXTI_Line11,
		.EXTI_Mode = EXTI_Mode_Interrupt,
		.EXTI_Trigger = EXTI_Trigger_Rising,
		.EXTI_LineCmd = ENABLE,
	};
	EXTI_Init(&exti);
	uwbloc.radio_ok = true;
}

static bool uwbloc_deck_test(void)
{
	return uwbloc.radio_ok;
}

static uint8_t uwbloc_deck_status(void)
{
	/* Cheap and non-blocking as the deck supervisor requires: a cached flag. */
	return (uint8_t)(uwbloc.radio_ok ? 0u : 1u);
}

static const DeckDriver uwbloc_deck_driver = {
	.vid = UWBLOC_DECK_VID,
	.pid = UWBLOC_DECK_PID,
	.name = "uwblocTag",
	.usedGpio = DECK_USING_IO_1 | DECK_USING_PC10 | DECK_USING_PC11,
	.usedPeriph = DECK_USING_SPI,
	/* As the stock Loco driver: the Crazyradio's low-interference mode. */
	.requiredLowInterferenceRadioMode = true,
	.init = uwbloc_deck_init,
	.test = uwbloc_deck_test,
	.status = uwbloc_deck_status,
};

DECK_DRIVER(uwbloc_deck_driver);

/* --- app task */

static void uwbloc_stats_update(void)
{
	const struct dist_table *t = &uwbloc.node.twr.table;
	uint32_t rangings = 0, failures = 0, corrections = 0;
	for (size_t i = 0; i < t->count; i++) {
		rangings += t->entry[i].rangings;
		failures += t->entry[i].failures;
		corrections += t->entry[i].corrections;
		if (i < UWBLOC_LOG_DISTANCES) {
			int32_t v = t->entry[i].value_mm;
			uwbloc.stats.distance_mm[i] = (uint16_t)(v < 0 ? 0 : v > 0xFFFF ? 0xFFFF : v);
		}
	}
	uwbloc.stats.rangings = rangings;
	uwbloc.stats.failures = failures;
	uwbloc.stats.corrections = corrections;
	uwbloc.stats.seq = t->seq;
	uwbloc.stats.anchors = t->count;
	uwbloc.stats.slot = uwbloc.node.twr.tdma.slot;
	uwbloc.stats.slot_count = uwbloc.node.twr.tdma.slot_count;
	uwbloc.stats.slot_state = (uint8_t)uwbloc.node.twr.tdma.state;
	uwbloc.stats.mode = uwbloc.node.mode;
	uwbloc.stats.tdoas = uwbloc.node.tdoa.count.tdoas;
	uwbloc.stats.tdoa_packets = uwbloc.node.tdoa.count.frames - uwbloc.node.tdoa.count.ignored;
	uwbloc.stats.rx_errors = uwbloc.dw.count.rx_errors;
	uwbloc.stats.rx_timeouts = uwbloc.dw.count.rx_timeouts;
	uwbloc.stats.spi_errors = uwbloc.dw.count.spi_errors;
}

static void uwbloc_dispatch(enum radio_event ev)
{
	uwbloc.deadline = tag_node_on_event(&uwbloc.node, ev, usecTimestamp());
}

static void uwbloc_radio_service(void)
{
	/* IRQ stays high while an event is pending, and one edge may carry two events. */
	enum radio_event ev;
	while (digitalRead(UWBLOC_IRQ_PIN) != 0) {
		int rc = dw1000_irq_handle(&uwbloc.dw, &ev);
		if (rc <= 0)
			break;
		uwbloc_dispatch(ev);
	}
}

static void uwbloc_app_service(void)
{
	uint8_t request[APPCHANNEL_MTU];
	uint8_t reply[APPCHANNEL_MTU];
	size_t n = appchannelReceiveDataPacket(request, sizeof request, 0);
	if (n == 0u)
		return;
	struct attitude_sample att = {
		.seq = uwbloc.attitude_seq++,
		.t_ms = T2M(xTaskGetTickCount()),
		/* As the stock estimator logs them; the host corrects pitch's sign (seed 5.2.2). */
		.roll_deg = logGetFloat(uwbloc.roll),
		.pitch_deg = logGetFloat(uwbloc.pitch),
		.yaw_deg = logGetFloat(uwbloc.yaw),
	};
	/* A config_set (anchors, slots, the mode) lets the engine re-plan: a new deadline. */
	int len = tag_node_handle(&uwbloc.node, &att, request, n, reply, sizeof reply, usecTimestamp(),
				  &uwbloc.deadline);
	uwbloc.stats.polls++;
	if (len > 0)
		(void)appchannelSendDataPacket(reply, (size_t)len);
}

static void uwbloc_settings_apply(void)
{
	if (!uwbloc.settings_changed)
		return;
	uwbloc.settings_changed = false;
	const struct dist_table *t = &uwbloc.node.twr.table;
	uint8_t ids[PROTO_MAX_ANCHORS];
	for (size_t i = 0; i < t->count; i++)
		ids[i] = t->entry[i].anchor_id;
	int rc = tag_engine_configure(&uwbloc.node.twr, ids, t->count, uwbloc.threshold_mm, uwbloc.rho_permille);
	if (rc < 0)
		DEBUG_PRINT("eq. 5.2 settings refused (%d)\n", rc);
}

void appMain()
{
	if (!uwbloc.radio_ok) {
		DEBUG_PRINT("no Loco deck or no DW1000: uwbloc idle\n");
		for (;;)
			vTaskDelay(M2T(1000));
	}
	uwbloc.roll = logGetVarId("stabilizer", "roll");
	uwbloc.pitch = logGetVarId("stabilizer", "pitch");
	uwbloc.yaw = logGetVarId("stabilizer", "yaw");
	uwbloc.task = xTaskGetCurrentTaskHandle();
	uwbloc_dispatch(RADIO_EVENT_INIT);

	for (;;) {
		/* An IRQ, or one tick: the host's poll and the engine's deadlines wait at most 1 ms. */
		(void)ulTaskNotifyTake(pdTRUE, M2T(1));
		uwbloc_radio_service();
		if (usecTimestamp() >= uwbloc.deadline)
			uwbloc_dispatch(RADIO_EVENT_TIMEOUT);
		uwbloc_settings_apply();
		uwbloc_app_service();
		uwbloc_stats_update();
	}
}

/* --- params and logs */

static void uwbloc_settings_changed(void)
{
	uwbloc.settings_changed = true;
}

PARAM_GROUP_START(uwbloc)
/* eq. 5.2 delta-d in mm: a jump larger than this is limited (0 = no onboard correction) */
PARAM_ADD_WITH_CALLBACK(PARAM_UINT16, threshold, &uwbloc.threshold_mm, uwbloc_settings_changed)
/* eq. 5.2 rho in 1/1000: the fraction of a limited jump that is kept */
PARAM_ADD_WITH_CALLBACK(PARAM_UINT16, rho, &uwbloc.rho_permille, uwbloc_settings_changed)
PARAM_ADD(PARAM_UINT8 | PARAM_RONLY, deckOk, &uwbloc.radio_ok)
PARAM_GROUP_STOP(uwbloc)

LOG_GROUP_START(uwbloc)
LOG_ADD(LOG_UINT32, rangings, &uwbloc.stats.rangings)
LOG_ADD(LOG_UINT32, failures, &uwbloc.stats.failures)
LOG_ADD(LOG_UINT32, corrections, &uwbloc.stats.corrections)
LOG_ADD(LOG_UINT32, rxErrors, &uwbloc.stats.rx_errors)
LOG_ADD(LOG_UINT32, rxTimeouts, &uwbloc.stats.rx_timeouts)
LOG_ADD(LOG_UINT32, spiErrors, &uwbloc.stats.spi_errors)
LOG_ADD(LOG_UINT32, polls, &uwbloc.stats.polls)
LOG_ADD(LOG_UINT8, seq, &uwbloc.stats.seq)
LOG_ADD(LOG_UINT8, anchors, &uwbloc.stats.anchors)
LOG_ADD(LOG_UINT8, slot, &uwbloc.stats.slot)
LOG_ADD(LOG_UINT8, slots, &uwbloc.stats.slot_count)
LOG_ADD(LOG_UINT8, slotState, &uwbloc.stats.slot_state)
LOG_ADD(LOG_UINT8, mode, &uwbloc.stats.mode)
LOG_ADD(LOG_UINT32, tdoas, &uwbloc.stats.tdoas)
LOG_ADD(LOG_UINT32, tdoaPackets, &uwbloc.stats.tdoa_packets)
LOG_GROUP_STOP(uwbloc)

/* Distances (mm, saturating) of the first eight configured anchors. */
LOG_GROUP_START(uwblocDist)
LOG_ADD(LOG_UINT16, d0, &uwbloc.stats.distance_mm[0])
LOG_ADD(LOG_UINT16, d1, &uwbloc.stats.distance_mm[1])
LOG_ADD(LOG_UINT16, d2, &uwbloc.stats.distance_mm[2])
LOG_ADD(LOG_UINT16, d3, &uwbloc.stats.distance_mm[3])
LOG_ADD(LOG_UINT16, d4, &uwbloc.stats.distance_mm[4])
LOG_ADD(LOG_UINT16, d5, &uwbloc.stats.distance_mm[5])
LOG_ADD(LOG_UINT16, d6, &uwbloc.stats.distance_mm[6])
LOG_ADD(LOG_UINT16, d7, &uwbloc.stats.distance_mm[7])
LOG_GROUP_STOP(uwblocDist)
