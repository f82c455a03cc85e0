/* DW1000 driver: register-level access over an SPI ops table plus a context pointer (the shape
 * of bitcraze/libdw1000), shared by the anchors and the Crazyflie deck. All state lives in
 * struct dw1000_dev, so several radios can coexist (the tests run two against two register
 * models). It implements struct radio_ops, so the engines run on it unchanged:
 *
 *     struct dw1000_dev dev;
 *     dw1000_init(&dev, &my_spi_ops, my_spi_ctx, &cfg);
 *     anchor_engine_init(&engine, &acfg, dw1000_radio(&dev));
 *     ...in the event loop, while the IRQ line is high:
 *     if (dw1000_irq_handle(&dev, &ev) > 0) deadline = anchor_engine_on_event(&engine, ev, now);
 *
 * Only dw1000_init() and dw1000_soft_reset() wait (reset, LDE load, PLL lock, through
 * ops->delay_us); everything else issues a few SPI transactions and returns. */
#ifndef UWBLOC_DW1000_H
#define UWBLOC_DW1000_H

#include "uwbloc/dw1000_regs.h"
#include "uwbloc/proto/proto_common.h"
#include "uwbloc/radio.h"

enum dw1000_spi_speed {
	DW1000_SPI_SLOW = 0, /* <= 3 MHz: while the DW1000 runs on its 19.2 MHz crystal (INIT) */
	DW1000_SPI_FAST,     /* <= 20 MHz: once its PLL is locked */
};

/* Hardware access, supplied by the platform. Each read/write is one SPI transaction with chip
 * select held low throughout: the 1-3 header octets, then `len` data octets (sent for a write,
 * clocked in for a read). Return 0 or a negative UWBLOC_ERR_*. */
struct dw1000_spi_ops {
	int (*read)(void *user, const uint8_t *header, size_t header_len, uint8_t *data, size_t len);
	int (*write)(void *user, const uint8_t *header, size_t header_len, const uint8_t *data,
		     size_t len);
	void (*set_speed)(void *user, enum dw1000_spi_speed speed);
	/* Pulse RSTn low and release it (never drive it high: the DW1000 drives it itself).
	 * Optional: NULL falls back to a soft reset through PMSC_CTRL0. */
	void (*reset)(void *user);
	/* Busy-wait at least `us` microseconds; only dw1000_init() calls it. */
	void (*delay_us)(void *user, uint32_t us);
};

struct dw1000_config {
	uint8_t channel;           /* 1, 2, 3, 4, 5 or 7 (the DWM1000's antenna covers 1, 2, 3, 5) */
	uint8_t preamble_code;     /* one of the channel's 64 MHz PRF codes: 9-12, or 17-20 on 4/7 */
	uint16_t pan_id;           /* PANADR; frame filtering stays off, the engines filter */
	uint16_t short_addr;
	uint16_t tx_antenna_delay; /* ticks, TX_ANTD: added to every TX timestamp by the radio */
	uint16_t rx_antenna_delay; /* ticks, LDE_RXANTD: subtracted from every RX timestamp */
	uint32_t rx_timeout_us;    /* frame wait timeout used by the radio ops' rx_start; 0 = none */
	bool smart_power;          /* smart TX power (more power for short frames, 7.2.31) */
};

struct dw1000_counters {
	uint32_t tx_frames;   /* TXFRS seen */
	uint32_t rx_frames;   /* RXFCG seen */
	uint32_t rx_errors;   /* PHY header, FCS, Reed-Solomon, SFD timeout, LDE errors */
	uint32_t rx_timeouts; /* RX_FWTO or preamble timeouts */
	uint32_t late_tx;     /* delayed transmissions refused because their time had passed */
	uint32_t spi_errors;  /* failed SPI transactions (reported by the platform's ops) */
};

struct dw1000_dev {
	const struct dw1000_spi_ops *ops;
	void *user;
	struct dw1000_config cfg;
	uint32_t sys_cfg;    /* shadow of SYS_CFG: a receive with a new timeout needs no read */
	uint16_t fwto_units; /* RX_FWTO last written, to skip rewriting it */
	bool rx_on;          /* the receiver was enabled and no RX event has ended it yet */
	bool tx_on;          /* a transmission was started and its TXFRS has not been seen yet */
	bool ready;          /* dw1000_init() succeeded */
	struct dw1000_counters count;
};

/* The defaults of uwbloc, the same radio settings as Bitcraze's Loco system (channel 2,
 * preamble code 9, PRF 64 MHz, 6.8 Mbps, 128-symbol preamble) so the two interoperate on the
 * air; antenna delays 16436 ticks each (Decawave's typical value at 64 MHz PRF). */
void dw1000_config_default(struct dw1000_config *cfg);

/* Bring the chip up as Decawave's reference driver does: reset it, check DEV_ID
 * (UWBLOC_ERR_HW if it is not 0xDECA0130, e.g. no chip or a dead SPI bus reading
 * 0x00000000/0xFFFFFFFF), force the crystal clock so the OTP reads are reliable, set the PLL
 * lock-detect tuning bit (EC_CTRL PLLLDT), apply the OTP's LDO tune and crystal trim, load the
 * LDE microcode, wait for CPLOCK, then program the channel, PRF, preamble, data rate, SFD,
 * antenna delays and the interrupt mask. Blocks for a few milliseconds through ops->delay_us. */
int dw1000_init(struct dw1000_dev *dev, const struct dw1000_spi_ops *ops, void *user,
		const struct dw1000_config *cfg);

/* Raw register access. `sub` is the sub-address (0..0x7FFF); the header is 1, 2 or 3 octets
 * depending on it. */
size_t dw1000_header_encode(uint8_t header[DW1000_SPI_HEADER_MAX], bool write, uint8_t reg,
			    uint16_t sub);
int dw1000_reg_read(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint8_t *data, size_t len);
int dw1000_reg_write(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, const uint8_t *data,
		     size_t len);
int dw1000_dev_id_read(struct dw1000_dev *dev, uint32_t *id);
/* PMSC soft reset of the whole chip (registers back to their reset values). */
int dw1000_soft_reset(struct dw1000_dev *dev);

/* Transmit frame[0..len) now (len <= 125: the radio appends the 2-byte FCS). flags:
 * RADIO_TX_RX_AFTER turns the receiver on as soon as the frame has left (WAIT4RESP). */
int dw1000_tx_start(struct dw1000_dev *dev, const uint8_t *frame, size_t len, unsigned flags);
/* Transmit at DW1000 time `at` (the radio ops' tx_start_at). DX_TIME ignores the low 9 bits,
 * so the frame leaves on the 512-tick (8 ns) boundary at or below `at`; *tx_stamp (may be NULL)
 * receives the TX timestamp the radio will report: that boundary plus the TX antenna delay.
 * Returns UWBLOC_ERR_TIMEOUT, sends nothing and counts late_tx when that boundary is less than
 * 155 us ahead of SYS_TIME (the preamble and the transmitter's power-up must fit before it) or
 * behind it, or when the chip raises HPDWARN after the command (then it is aborted). */
int dw1000_tx_start_delayed(struct dw1000_dev *dev, const uint8_t *frame, size_t len,
			    unsigned flags, uwb_ts at, uwb_ts *tx_stamp);
/* Turn the receiver on; timeout_us > 0 arms the frame wait timeout (RADIO_EVENT_RX_TIMEOUT,
 * in units of 1.026 us, at most 67.2 ms). */
int dw1000_rx_enable(struct dw1000_dev *dev, uint32_t timeout_us);
int dw1000_trx_off(struct dw1000_dev *dev);
/* Copy the received frame without its FCS into buf; returns its length, UWBLOC_ERR_NOSPACE
 * if it does not fit, UWBLOC_ERR_RADIO if the radio reports a frame shorter than an FCS. */
int dw1000_rx_read(struct dw1000_dev *dev, uint8_t *buf, size_t cap);
/* 40-bit timestamps, antenna-delay compensated by the radio. */
int dw1000_tx_timestamp(struct dw1000_dev *dev, uwb_ts *ts);
int dw1000_rx_timestamp(struct dw1000_dev *dev, uwb_ts *ts);
/* SYS_TIME: the free-running counter (its low 9 bits are always zero). */
int dw1000_sys_time(struct dw1000_dev *dev, uwb_ts *ts);

/* For the platform's IRQ handling: read SYS_STATUS, acknowledge the most urgent pending event
 * and report it in *ev. Returns 1 when *ev holds an event, 0 when nothing (more) is pending, or
 * a negative error. Call it until it returns <= 0: one interrupt can carry two events (a frame
 * sent and the answer already received), reported sent-first. A receive error or timeout also
 * resets the receiver, which the User Manual requires after those events so that the next
 * frame gets a correct timestamp. */
int dw1000_irq_handle(struct dw1000_dev *dev, enum radio_event *ev);

/* The radio as the engines drive it: one static const ops table for every device, user = dev. */
struct radio dw1000_radio(struct dw1000_dev *dev);

#endif
