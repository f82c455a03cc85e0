/* DW1000 driver: see uwbloc/dw1000.h. Register numbers and values come from dw1000_regs.h;
 * this file holds the sequences (reset, LDE load, configuration, TX, RX, IRQ handling). */
#include "uwbloc/dw1000.h"

#include <string.h>

/* Largest frame the engines hand us: the 127-octet PHY payload minus the 2-octet FCS. */
#define DW1000_FRAME_MAX 125u
#define DW1000_FCS_LEN 2u
/* Low 9 bits of DX_TIME are ignored by the chip (delayed TX on a 512-tick grid). */
#define DW1000_DX_TIME_GRID_MASK ((uwb_ts)0x1FF)
/* The shortest lead a delayed transmission is given (User Manual 3.3, Delayed Transmission):
 * DX_TIME is the RMARKER's time, so the chip starts the preamble one synchronisation header
 * earlier, 128 + 8 symbols of 1017.63 ns = 138.4 us in this driver's mode; a start time already
 * passed raises HPDWARN, but the few microseconds the transmitter needs to power up are not
 * part of that check, and a late power-up corrupts the first preamble symbols. 155 us leaves
 * those and the two SPI writes after the check. */
#define DW1000_TX_MIN_LEAD_US 155u
#define DW1000_TX_MIN_LEAD_TICKS ((uwb_ts)DW1000_TX_MIN_LEAD_US * (PROTO_TICK_HZ / 1000000u))
/* A lead of half the 40-bit counter's period or more means `at` lies behind (HPDWARN's rule). */
#define DW1000_TX_HALF_PERIOD ((uwb_ts)1 << 39)
/* How long dw1000_init() waits for the clock PLL to report lock before giving up. */
#define DW1000_PLL_LOCK_TRIES 20u
#define DW1000_PLL_LOCK_STEP_US 50u
/* After a hard or soft reset the chip needs its crystal and power-up sequence. */
#define DW1000_RESET_SETTLE_US 5000u
/* LDELOAD needs 150 us on the crystal clock (2.5.5). */
#define DW1000_LDE_LOAD_US 150u

/* Per-channel analog settings (2.5.5; 7.2.31, 7.2.41, 7.2.43, 7.2.44), PRF 64 MHz. */
struct dw1000_channel_tune {
	uint8_t channel;
	uint8_t rf_rxctrlh;
	uint8_t tc_pgdelay;
	uint8_t fs_plltune;
	uint32_t rf_txctrl;
	uint32_t fs_pllcfg;
	uint32_t tx_power_smart;  /* smart TX power on (DIS_STXP = 0) */
	uint32_t tx_power_manual; /* smart TX power off */
	uint8_t first_code;       /* the channel's 64 MHz PRF preamble codes: first..first+3 */
};

static const struct dw1000_channel_tune dw1000_channels[] = {
	{1, DW1000_RF_RXCTRLH_NARROW, 0xC9u, 0x1Eu, 0x00005C40u, 0x09000407u, 0x07274767u,
	 0x67676767u, 9u},
	{2, DW1000_RF_RXCTRLH_NARROW, 0xC2u, 0x26u, 0x00045CA0u, 0x08400508u, 0x07274767u,
	 0x67676767u, 9u},
	{3, DW1000_RF_RXCTRLH_NARROW, 0xC5u, 0x56u, 0x00086CC0u, 0x08401009u, 0x2B4B6B8Bu,
	 0x8B8B8B8Bu, 9u},
	{4, DW1000_RF_RXCTRLH_WIDE, 0x95u, 0x26u, 0x00045C80u, 0x08400508u, 0x3A5A7A9Au,
	 0x9A9A9A9Au, 17u},
	{5, DW1000_RF_RXCTRLH_NARROW, 0xC0u, 0xBEu, 0x001E3FE0u, 0x0800041Du, 0x25456585u,
	 0x85858585u, 9u},
	{7, DW1000_RF_RXCTRLH_WIDE, 0x93u, 0xBEu, 0x001E7DE0u, 0x0800041Du, 0x5171B1D1u,
	 0xD1D1D1D1u, 17u},
};

/* LDE_REPC per preamble code at 850 kbps / 6.8 Mbps (7.2.47): index code - 9 for 9..12,
 * code - 13 for 17..20. */
static const uint16_t dw1000_lde_repc[8] = {
	0x28F4u, 0x3332u, 0x3AE0u, 0x3D70u, /* codes 9, 10, 11, 12 */
	0x3332u, 0x35C2u, 0x35C2u, 0x47AEu, /* codes 17, 18, 19, 20 */
};

/* --- little-endian helpers: the DW1000 sends the least significant octet first */

static void dw1000_le_put(uint8_t *p, uint64_t v, size_t n)
{
	for (size_t i = 0; i < n; i++)
		p[i] = (uint8_t)(v >> (8u * i));
}

static uint64_t dw1000_le_get(const uint8_t *p, size_t n)
{
	uint64_t v = 0;
	for (size_t i = n; i > 0; i--)
		v = (v << 8) | p[i - 1];
	return v;
}

static const struct dw1000_channel_tune *dw1000_channel_find(uint8_t channel)
{
	for (size_t i = 0; i < sizeof dw1000_channels / sizeof dw1000_channels[0]; i++)
		if (dw1000_channels[i].channel == channel)
			return &dw1000_channels[i];
	return NULL;
}

static bool dw1000_code_valid(const struct dw1000_channel_tune *ch, uint8_t code)
{
	return code >= ch->first_code && code < ch->first_code + 4u;
}

static uint16_t dw1000_repc_for(uint8_t code)
{
	return dw1000_lde_repc[code >= 17u ? code - 13u : code - 9u];
}

/* --- register access */

size_t dw1000_header_encode(uint8_t header[DW1000_SPI_HEADER_MAX], bool write, uint8_t reg,
			    uint16_t sub)
{
	header[0] = (uint8_t)((write ? DW1000_SPI_WRITE : 0u) | (reg & DW1000_SPI_REG_MASK));
	if (sub == 0u)
		return 1u;
	header[0] = (uint8_t)(header[0] | DW1000_SPI_SUB);
	header[1] = (uint8_t)(sub & DW1000_SPI_SUB_LO_MASK);
	if (sub <= DW1000_SPI_SUB_LO_MASK)
		return 2u;
	header[1] = (uint8_t)(header[1] | DW1000_SPI_EXT);
	header[2] = (uint8_t)(sub >> 7);
	return 3u;
}

static int dw1000_check_access(const struct dw1000_dev *dev, uint8_t reg, uint16_t sub,
			       const void *data, size_t len)
{
	if (dev == NULL || dev->ops == NULL || (data == NULL && len > 0u))
		return UWBLOC_ERR_ARG;
	if (reg > DW1000_SPI_REG_MASK || sub > DW1000_SPI_SUB_MAX)
		return UWBLOC_ERR_ARG;
	return UWBLOC_OK;
}

int dw1000_reg_read(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint8_t *data, size_t len)
{
	int rc = dw1000_check_access(dev, reg, sub, data, len);
	if (rc < 0)
		return rc;
	uint8_t header[DW1000_SPI_HEADER_MAX];
	size_t hlen = dw1000_header_encode(header, false, reg, sub);
	rc = dev->ops->read(dev->user, header, hlen, data, len);
	if (rc < 0)
		dev->count.spi_errors++;
	return rc < 0 ? rc : UWBLOC_OK;
}

int dw1000_reg_write(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, const uint8_t *data,
		     size_t len)
{
	int rc = dw1000_check_access(dev, reg, sub, data, len);
	if (rc < 0)
		return rc;
	uint8_t header[DW1000_SPI_HEADER_MAX];
	size_t hlen = dw1000_header_encode(header, true, reg, sub);
	rc = dev->ops->write(dev->user, header, hlen, data, len);
	if (rc < 0)
		dev->count.spi_errors++;
	return rc < 0 ? rc : UWBLOC_OK;
}

static int dw1000_write_u8(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint8_t v)
{
	return dw1000_reg_write(dev, reg, sub, &v, 1u);
}

static int dw1000_write_u16(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint16_t v)
{
	uint8_t b[2];
	dw1000_le_put(b, v, sizeof b);
	return dw1000_reg_write(dev, reg, sub, b, sizeof b);
}

static int dw1000_write_u32(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint32_t v)
{
	uint8_t b[4];
	dw1000_le_put(b, v, sizeof b);
	return dw1000_reg_write(dev, reg, sub, b, sizeof b);
}

static int dw1000_read_u32(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint32_t *v)
{
	uint8_t b[4];
	int rc = dw1000_reg_read(dev, reg, sub, b, sizeof b);
	*v = rc < 0 ? 0u : (uint32_t)dw1000_le_get(b, sizeof b);
	return rc;
}

static int dw1000_read_ts(struct dw1000_dev *dev, uint8_t reg, uwb_ts *ts)
{
	if (ts == NULL)
		return UWBLOC_ERR_ARG;
	uint8_t b[DW1000_LEN_TIMESTAMP];
	int rc = dw1000_reg_read(dev, reg, 0u, b, sizeof b);
	*ts = rc < 0 ? 0u : (dw1000_le_get(b, sizeof b) & UWB_TS_MASK);
	return rc;
}

/* Abort on the first failed transaction: a half-programmed radio must not look ready. */
#define DW1000_TRY(expr)                                                                        \
	do {                                                                                    \
		int dw1000_try_rc_ = (expr);                                                    \
		if (dw1000_try_rc_ < 0)                                                         \
			return dw1000_try_rc_;                                                  \
	} while (0)

int dw1000_dev_id_read(struct dw1000_dev *dev, uint32_t *id)
{
	if (id == NULL)
		return UWBLOC_ERR_ARG;
	return dw1000_read_u32(dev, DW1000_REG_DEV_ID, 0u, id);
}

static void dw1000_delay(struct dw1000_dev *dev, uint32_t us)
{
	if (dev->ops->delay_us != NULL)
		dev->ops->delay_us(dev->user, us);
}

int dw1000_soft_reset(struct dw1000_dev *dev)
{
	if (dev == NULL || dev->ops == NULL)
		return UWBLOC_ERR_ARG;
	/* The reset must run on the crystal clock (SYSCLKS = 01), and SPI must be slow there. */
	dev->ops->set_speed(dev->user, DW1000_SPI_SLOW);
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_CTRL0,
				   (uint8_t)DW1000_PMSC_CTRL0_SYSCLK_XTI));
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_SOFTRESET,
				   DW1000_PMSC_SOFTRESET_ALL));
	dw1000_delay(dev, 10u);
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_SOFTRESET,
				   DW1000_PMSC_SOFTRESET_CLEAR));
	dev->rx_on = false;
	dev->tx_on = false;
	return UWBLOC_OK;
}

/* Receiver-only reset (PMSC_CTRL0 SOFTRESET = 1110, then 1111). */
static int dw1000_rx_reset(struct dw1000_dev *dev)
{
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_SOFTRESET,
				   DW1000_PMSC_SOFTRESET_RX));
	return dw1000_write_u8(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_SOFTRESET,
			       DW1000_PMSC_SOFTRESET_CLEAR);
}

/* One 32-bit word of OTP memory (OTP read sequence of 6.3: address, OTPRDEN|OTPREAD, data). */
static int dw1000_otp_read(struct dw1000_dev *dev, uint16_t addr, uint32_t *word)
{
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_ADDR, addr));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_CTRL,
				    DW1000_OTP_CTRL_OTPRDEN | DW1000_OTP_CTRL_OTPREAD));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_CTRL,
				    DW1000_OTP_CTRL_OTPRDEN));
	DW1000_TRY(dw1000_read_u32(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_RDAT, word));
	return dw1000_write_u16(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_CTRL, 0u);
}

/* Microcode of the leading edge detector, without which RX timestamps are wrong (2.5.5). */
static int dw1000_lde_load(struct dw1000_dev *dev)
{
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_CTRL0,
				    DW1000_PMSC_CTRL0_LDE_PREP));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_CTRL,
				    DW1000_OTP_CTRL_LDELOAD));
	dw1000_delay(dev, DW1000_LDE_LOAD_US);
	return dw1000_write_u16(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_CTRL0,
				DW1000_PMSC_CTRL0_LDE_DONE);
}

static int dw1000_pll_wait(struct dw1000_dev *dev)
{
	for (uint32_t i = 0; i < DW1000_PLL_LOCK_TRIES; i++) {
		uint32_t status;
		DW1000_TRY(dw1000_read_u32(dev, DW1000_REG_SYS_STATUS, 0u, &status));
		if (status & DW1000_SYS_STATUS_CPLOCK)
			return UWBLOC_OK;
		dw1000_delay(dev, DW1000_PLL_LOCK_STEP_US);
	}
	return UWBLOC_ERR_HW;
}

/* TX_FCTRL for a PSDU (frame + FCS) of psdu_len octets in this driver's one mode. */
static uint32_t dw1000_tx_fctrl_value(size_t psdu_len)
{
	return (uint32_t)(psdu_len & DW1000_TX_FCTRL_TFLEN_MASK) | DW1000_TX_FCTRL_TXBR_6M8 |
	       DW1000_TX_FCTRL_TXPRF_64M | DW1000_TX_FCTRL_PSR_128;
}

static uint32_t dw1000_chan_ctrl_value(const struct dw1000_config *cfg)
{
	return ((uint32_t)cfg->channel << DW1000_CHAN_CTRL_TX_CHAN_SHIFT) |
	       ((uint32_t)cfg->channel << DW1000_CHAN_CTRL_RX_CHAN_SHIFT) |
	       DW1000_CHAN_CTRL_RXPRF_64M |
	       ((uint32_t)cfg->preamble_code << DW1000_CHAN_CTRL_TX_PCODE_SHIFT) |
	       ((uint32_t)cfg->preamble_code << DW1000_CHAN_CTRL_RX_PCODE_SHIFT);
}

/* Everything that depends on the configuration (2.5.5's list of defaults to change, for PRF
 * 64 MHz, 6.8 Mbps, preamble 128, PAC 8, standard 8-symbol SFD). The standard SFD, not
 * Decawave's: at 6.8 Mbps the User Manual recommends it, and it is what other 802.15.4 UWB
 * radios (and the Loco deck) send. */
static int dw1000_configure(struct dw1000_dev *dev, const struct dw1000_channel_tune *ch,
			    uint8_t xtal_trim)
{
	const struct dw1000_config *cfg = &dev->cfg;
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_PANADR, 0u,
				    ((uint32_t)cfg->pan_id << 16) | cfg->short_addr));
	dev->sys_cfg = DW1000_SYS_CFG_HIRQ_POL | DW1000_SYS_CFG_DIS_DRXB |
		       (cfg->smart_power ? 0u : DW1000_SYS_CFG_DIS_STXP);
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_CFG, 0u, dev->sys_cfg));
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_CHAN_CTRL, 0u, dw1000_chan_ctrl_value(cfg)));
	/* Rewritten with the length before every TX; set now so the chip's TX and RX halves
	 * agree on the mode from the start. */
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_TX_FCTRL, 0u, dw1000_tx_fctrl_value(0u)));

	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_AGC_CTRL, DW1000_SUB_AGC_TUNE1,
				    DW1000_AGC_TUNE1_PRF64));
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_AGC_CTRL, DW1000_SUB_AGC_TUNE2,
				    DW1000_AGC_TUNE2_VALUE));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_DRX_CONF, DW1000_SUB_DRX_TUNE0B,
				    DW1000_DRX_TUNE0B_6M8_STD));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_DRX_CONF, DW1000_SUB_DRX_TUNE1A,
				    DW1000_DRX_TUNE1A_PRF64));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_DRX_CONF, DW1000_SUB_DRX_TUNE1B,
				    DW1000_DRX_TUNE1B_6M8_128));
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_DRX_CONF, DW1000_SUB_DRX_TUNE2,
				    DW1000_DRX_TUNE2_PAC8_64));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_DRX_CONF, DW1000_SUB_DRX_TUNE4H,
				    DW1000_DRX_TUNE4H_PRE128));

	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_RF_CONF, DW1000_SUB_RF_RXCTRLH, ch->rf_rxctrlh));
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_RF_CONF, DW1000_SUB_RF_TXCTRL, ch->rf_txctrl));
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_TX_CAL, DW1000_SUB_TC_PGDELAY, ch->tc_pgdelay));
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_FS_CTRL, DW1000_SUB_FS_PLLCFG, ch->fs_pllcfg));
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_FS_CTRL, DW1000_SUB_FS_PLLTUNE, ch->fs_plltune));
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_FS_CTRL, DW1000_SUB_FS_XTALT,
				   (uint8_t)(DW1000_FS_XTALT_HIGH_BITS | (xtal_trim & 0x1Fu))));
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_TX_POWER, 0u,
				    cfg->smart_power ? ch->tx_power_smart : ch->tx_power_manual));

	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_LDE_IF, DW1000_SUB_LDE_CFG1,
				   DW1000_LDE_CFG1_VALUE));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_LDE_IF, DW1000_SUB_LDE_CFG2,
				    DW1000_LDE_CFG2_PRF64));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_LDE_IF, DW1000_SUB_LDE_REPC,
				    dw1000_repc_for(cfg->preamble_code)));

	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_TX_ANTD, 0u, cfg->tx_antenna_delay));
	DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_LDE_IF, DW1000_SUB_LDE_RXANTD,
				    cfg->rx_antenna_delay));

	/* Start from a clean slate: nothing pending, then unmask only what the engines use. */
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u,
				    DW1000_SYS_STATUS_ALL_TX | DW1000_SYS_STATUS_RX_GOOD |
					    DW1000_SYS_STATUS_RX_ERR | DW1000_SYS_STATUS_RX_TO |
					    DW1000_SYS_STATUS_HPDWARN));
	return dw1000_write_u32(dev, DW1000_REG_SYS_MASK, 0u,
				DW1000_SYS_STATUS_TXFRS | DW1000_SYS_STATUS_RXFCG |
					DW1000_SYS_STATUS_RX_ERR | DW1000_SYS_STATUS_RX_TO);
}

void dw1000_config_default(struct dw1000_config *cfg)
{
	if (cfg == NULL)
		return;
	/* Channel 2 (3993.6 MHz, 499.2 MHz wide) as Bitcraze's Loco system: interoperable with
	 * Loco decks and anchors on the air, lower path loss than channel 5 at 6.5 GHz, and within
	 * the DWM1000's antenna range (channels 1, 2, 3, 5). */
	*cfg = (struct dw1000_config){
		.channel = 2u,
		.preamble_code = 9u,
		.pan_id = 0xDECAu,
		.short_addr = 0xFFFFu,
		.tx_antenna_delay = 16436u,
		.rx_antenna_delay = 16436u,
		.rx_timeout_us = 0u,
		.smart_power = true,
	};
}

int dw1000_init(struct dw1000_dev *dev, const struct dw1000_spi_ops *ops, void *user,
		const struct dw1000_config *cfg)
{
	if (dev == NULL || ops == NULL || cfg == NULL || ops->read == NULL || ops->write == NULL ||
	    ops->set_speed == NULL)
		return UWBLOC_ERR_ARG;
	const struct dw1000_channel_tune *ch = dw1000_channel_find(cfg->channel);
	if (ch == NULL || !dw1000_code_valid(ch, cfg->preamble_code))
		return UWBLOC_ERR_RANGE;

	*dev = (struct dw1000_dev){.ops = ops, .user = user, .cfg = *cfg};
	ops->set_speed(user, DW1000_SPI_SLOW);
	if (ops->reset != NULL)
		ops->reset(user);
	else
		DW1000_TRY(dw1000_soft_reset(dev));
	dw1000_delay(dev, DW1000_RESET_SETTLE_US);

	uint32_t id;
	DW1000_TRY(dw1000_dev_id_read(dev, &id));
	if (id != DW1000_DEV_ID_VALUE)
		return UWBLOC_ERR_HW;

	/* After any reset the clocks are automatic again: force the crystal so the OTP reads are
	 * reliable, and tune the PLL lock detector before anything waits on CPLOCK. */
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_PMSC, DW1000_SUB_PMSC_CTRL0,
				   (uint8_t)DW1000_PMSC_CTRL0_SYSCLK_XTI));
	DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_EXT_SYNC, DW1000_SUB_EC_CTRL,
				   (uint8_t)DW1000_EC_CTRL_PLLLDT));

	/* Factory calibration from OTP (2.5.5): LDO tune if programmed, crystal trim. */
	uint32_t ldotune, xtal;
	DW1000_TRY(dw1000_otp_read(dev, DW1000_OTP_ADDR_LDOTUNE, &ldotune));
	if ((ldotune & 0xFFu) != 0u)
		DW1000_TRY(dw1000_write_u8(dev, DW1000_REG_OTP_IF, DW1000_SUB_OTP_SF,
					   DW1000_OTP_SF_LDO_KICK));
	DW1000_TRY(dw1000_otp_read(dev, DW1000_OTP_ADDR_XTAL, &xtal));
	uint8_t trim = (uint8_t)(xtal & 0x1Fu);
	if (trim == 0u)
		trim = DW1000_FS_XTALT_MIDRANGE;

	DW1000_TRY(dw1000_lde_load(dev)); /* ends with the clocks back on automatic: the PLL */
	DW1000_TRY(dw1000_pll_wait(dev));
	ops->set_speed(user, DW1000_SPI_FAST);
	DW1000_TRY(dw1000_configure(dev, ch, trim));
	dev->ready = true;
	return UWBLOC_OK;
}

/* --- transmit and receive */

static int dw1000_sys_ctrl(struct dw1000_dev *dev, uint32_t bits)
{
	return dw1000_write_u32(dev, DW1000_REG_SYS_CTRL, 0u, bits);
}

/* Every TX and RX event bit: what a transceiver-off or a new receive must not leave behind. */
#define DW1000_SYS_STATUS_TRX_EVENTS                                                          \
	(DW1000_SYS_STATUS_ALL_TX | DW1000_SYS_STATUS_RX_GOOD | DW1000_SYS_STATUS_RX_ERR |     \
	 DW1000_SYS_STATUS_RX_TO)

int dw1000_trx_off(struct dw1000_dev *dev)
{
	if (dev == NULL || !dev->ready)
		return UWBLOC_ERR_STATE;
	dev->rx_on = false;
	dev->tx_on = false;
	DW1000_TRY(dw1000_sys_ctrl(dev, DW1000_SYS_CTRL_TRXOFF));
	/* An event latched just before the stop would otherwise reach the engine later, as if
	 * it belonged to whatever it starts next. */
	return dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u, DW1000_SYS_STATUS_TRX_EVENTS);
}

/* Common part of immediate and delayed TX: idle the transceiver, load buffer and length. */
static int dw1000_tx_prepare(struct dw1000_dev *dev, const uint8_t *frame, size_t len)
{
	if (dev == NULL || frame == NULL || len == 0u)
		return UWBLOC_ERR_ARG;
	if (!dev->ready)
		return UWBLOC_ERR_STATE;
	if (len > DW1000_FRAME_MAX)
		return UWBLOC_ERR_RANGE;
	/* A receiver left on (an anchor listening), or a transmission not finished (a delayed one
	 * still waiting for its time), must be stopped before TXSTRT; stopping clears the status
	 * bits too, else clear the TX ones so TXFRS means this frame. */
	if (dev->rx_on || dev->tx_on)
		DW1000_TRY(dw1000_trx_off(dev));
	else
		DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u, DW1000_SYS_STATUS_ALL_TX));
	DW1000_TRY(dw1000_reg_write(dev, DW1000_REG_TX_BUFFER, 0u, frame, len));
	return dw1000_write_u32(dev, DW1000_REG_TX_FCTRL, 0u,
				dw1000_tx_fctrl_value(len + DW1000_FCS_LEN));
}

static uint32_t dw1000_tx_ctrl_bits(unsigned flags)
{
	return DW1000_SYS_CTRL_TXSTRT |
	       ((flags & RADIO_TX_RX_AFTER) ? DW1000_SYS_CTRL_WAIT4RESP : 0u);
}

int dw1000_tx_start(struct dw1000_dev *dev, const uint8_t *frame, size_t len, unsigned flags)
{
	DW1000_TRY(dw1000_tx_prepare(dev, frame, len));
	DW1000_TRY(dw1000_sys_ctrl(dev, dw1000_tx_ctrl_bits(flags)));
	/* With WAIT4RESP the chip turns its receiver on by itself after the frame. */
	dev->rx_on = (flags & RADIO_TX_RX_AFTER) != 0u;
	dev->tx_on = true;
	return UWBLOC_OK;
}

/* A delayed transmission refused: nothing is sent, the caller hears UWBLOC_ERR_TIMEOUT. */
static int dw1000_tx_late(struct dw1000_dev *dev)
{
	dev->count.late_tx++;
	return UWBLOC_ERR_TIMEOUT;
}

int dw1000_tx_start_delayed(struct dw1000_dev *dev, const uint8_t *frame, size_t len,
			    unsigned flags, uwb_ts at, uwb_ts *tx_stamp)
{
	DW1000_TRY(dw1000_tx_prepare(dev, frame, len));
	uwb_ts when = at & UWB_TS_MASK & ~DW1000_DX_TIME_GRID_MASK;
	/* Too close, or behind: refused before the chip is asked (the frame stays unsent in the
	 * buffer). Read after the buffer is loaded, the slow part, so the lead is the real one. */
	uwb_ts sys_now;
	DW1000_TRY(dw1000_sys_time(dev, &sys_now));
	uwb_ts lead = (when - sys_now) & UWB_TS_MASK;
	if (lead >= DW1000_TX_HALF_PERIOD || lead < DW1000_TX_MIN_LEAD_TICKS)
		return dw1000_tx_late(dev);
	uint8_t b[DW1000_LEN_TIMESTAMP];
	dw1000_le_put(b, when, sizeof b);
	DW1000_TRY(dw1000_reg_write(dev, DW1000_REG_DX_TIME, 0u, b, sizeof b));
	DW1000_TRY(dw1000_sys_ctrl(dev, dw1000_tx_ctrl_bits(flags) | DW1000_SYS_CTRL_TXDLYS));
	dev->tx_on = true;
	/* The start time passed between the check and the command (the SPI was held up): HPDWARN
	 * is raised at once, and the chip would wait a whole 17 s counter period before sending.
	 * Abort instead and tell the caller. */
	uint32_t status;
	DW1000_TRY(dw1000_read_u32(dev, DW1000_REG_SYS_STATUS, 0u, &status));
	if (status & DW1000_SYS_STATUS_HPDWARN) {
		DW1000_TRY(dw1000_trx_off(dev));
		DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u,
					    DW1000_SYS_STATUS_HPDWARN | DW1000_SYS_STATUS_ALL_TX));
		return dw1000_tx_late(dev);
	}
	dev->rx_on = (flags & RADIO_TX_RX_AFTER) != 0u;
	if (tx_stamp != NULL)
		*tx_stamp = (when + dev->cfg.tx_antenna_delay) & UWB_TS_MASK;
	return UWBLOC_OK;
}

int dw1000_rx_enable(struct dw1000_dev *dev, uint32_t timeout_us)
{
	if (dev == NULL || !dev->ready)
		return UWBLOC_ERR_STATE;
	uint32_t units = 0u;
	if (timeout_us > 0u) {
		/* Round up so the wait is never shorter than asked; saturate at 67.2 ms. */
		uint64_t u = ((uint64_t)timeout_us * DW1000_FWTO_UNITS_PER_40US + 39u) / 40u;
		units = u > DW1000_FWTO_MAX ? DW1000_FWTO_MAX : (uint32_t)u;
	}
	if (units != 0u && units != dev->fwto_units) {
		DW1000_TRY(dw1000_write_u16(dev, DW1000_REG_RX_FWTO, 0u, (uint16_t)units));
		dev->fwto_units = (uint16_t)units;
	}
	uint32_t sys_cfg = units != 0u ? (dev->sys_cfg | DW1000_SYS_CFG_RXWTOE)
				       : (dev->sys_cfg & ~DW1000_SYS_CFG_RXWTOE);
	if (sys_cfg != dev->sys_cfg) {
		DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_CFG, 0u, sys_cfg));
		dev->sys_cfg = sys_cfg;
	}
	/* A stale timeout or error from an earlier receive must not end this one. */
	DW1000_TRY(dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u,
				    DW1000_SYS_STATUS_RX_GOOD | DW1000_SYS_STATUS_RX_ERR |
					    DW1000_SYS_STATUS_RX_TO));
	DW1000_TRY(dw1000_sys_ctrl(dev, DW1000_SYS_CTRL_RXENAB));
	dev->rx_on = true;
	return UWBLOC_OK;
}

int dw1000_rx_read(struct dw1000_dev *dev, uint8_t *buf, size_t cap)
{
	if (dev == NULL || (buf == NULL && cap > 0u))
		return UWBLOC_ERR_ARG;
	if (!dev->ready)
		return UWBLOC_ERR_STATE;
	uint32_t finfo;
	DW1000_TRY(dw1000_read_u32(dev, DW1000_REG_RX_FINFO, 0u, &finfo));
	size_t flen = finfo & DW1000_RX_FINFO_LEN_MASK;
	if (flen < DW1000_FCS_LEN)
		return UWBLOC_ERR_RADIO;
	size_t len = flen - DW1000_FCS_LEN;
	if (len > cap)
		return UWBLOC_ERR_NOSPACE;
	if (len > 0u)
		DW1000_TRY(dw1000_reg_read(dev, DW1000_REG_RX_BUFFER, 0u, buf, len));
	return (int)len;
}

int dw1000_tx_timestamp(struct dw1000_dev *dev, uwb_ts *ts)
{
	return dw1000_read_ts(dev, DW1000_REG_TX_TIME, ts);
}

int dw1000_rx_timestamp(struct dw1000_dev *dev, uwb_ts *ts)
{
	return dw1000_read_ts(dev, DW1000_REG_RX_TIME, ts);
}

int dw1000_sys_time(struct dw1000_dev *dev, uwb_ts *ts)
{
	return dw1000_read_ts(dev, DW1000_REG_SYS_TIME, ts);
}

/* --- interrupts */

static int dw1000_status_clear(struct dw1000_dev *dev, uint32_t bits)
{
	return dw1000_write_u32(dev, DW1000_REG_SYS_STATUS, 0u, bits);
}

int dw1000_irq_handle(struct dw1000_dev *dev, enum radio_event *ev)
{
	if (dev == NULL || ev == NULL)
		return UWBLOC_ERR_ARG;
	if (!dev->ready)
		return UWBLOC_ERR_STATE;
	uint32_t status;
	DW1000_TRY(dw1000_read_u32(dev, DW1000_REG_SYS_STATUS, 0u, &status));

	/* Sent first: the engines expect PACKET_SENT before the answer to that frame. */
	if (status & DW1000_SYS_STATUS_TXFRS) {
		DW1000_TRY(dw1000_status_clear(dev, DW1000_SYS_STATUS_ALL_TX));
		dev->tx_on = false;
		dev->count.tx_frames++;
		*ev = RADIO_EVENT_PACKET_SENT;
		return 1;
	}
	const uint32_t rx_all =
		DW1000_SYS_STATUS_RX_GOOD | DW1000_SYS_STATUS_RX_ERR | DW1000_SYS_STATUS_RX_TO;
	if (status & (DW1000_SYS_STATUS_RX_ERR | DW1000_SYS_STATUS_RX_TO)) {
		bool failed = (status & DW1000_SYS_STATUS_RX_ERR) != 0u;
		DW1000_TRY(dw1000_status_clear(dev, rx_all));
		DW1000_TRY(dw1000_rx_reset(dev));
		dev->rx_on = false;
		if (failed)
			dev->count.rx_errors++;
		else
			dev->count.rx_timeouts++;
		*ev = failed ? RADIO_EVENT_RX_FAILED : RADIO_EVENT_RX_TIMEOUT;
		return 1;
	}
	if (status & DW1000_SYS_STATUS_RXFCG) {
		/* Clearing the status leaves the frame in the (single) receive buffer. */
		DW1000_TRY(dw1000_status_clear(dev, DW1000_SYS_STATUS_RX_GOOD));
		dev->rx_on = false;
		dev->count.rx_frames++;
		*ev = RADIO_EVENT_PACKET_RECEIVED;
		return 1;
	}
	return 0;
}

/* --- struct radio_ops; `user` is the struct dw1000_dev * */

static int dw1000_ops_tx_start(void *user, const uint8_t *frame, size_t len, unsigned flags)
{
	return dw1000_tx_start(user, frame, len, flags);
}

static int dw1000_ops_tx_start_at(void *user, const uint8_t *frame, size_t len, unsigned flags, uwb_ts at)
{
	return dw1000_tx_start_delayed(user, frame, len, flags, at, NULL);
}

static int dw1000_ops_rx_start(void *user)
{
	struct dw1000_dev *dev = user;
	if (dev == NULL)
		return UWBLOC_ERR_ARG;
	return dw1000_rx_enable(dev, dev->cfg.rx_timeout_us);
}

static int dw1000_ops_trx_off(void *user)
{
	return dw1000_trx_off(user);
}

static int dw1000_ops_rx_read(void *user, uint8_t *buf, size_t cap)
{
	return dw1000_rx_read(user, buf, cap);
}

static int dw1000_ops_tx_timestamp(void *user, uwb_ts *ts)
{
	return dw1000_tx_timestamp(user, ts);
}

static int dw1000_ops_rx_timestamp(void *user, uwb_ts *ts)
{
	return dw1000_rx_timestamp(user, ts);
}

/* Read-only and shared: a device re-initialised (dw1000_init clears the struct) keeps working
 * radios, and the core keeps no writable object outside the context structs. */
static const struct radio_ops dw1000_radio_ops = {
	.tx_start = dw1000_ops_tx_start,
	.tx_start_at = dw1000_ops_tx_start_at,
	.rx_start = dw1000_ops_rx_start,
	.trx_off = dw1000_ops_trx_off,
	.rx_read = dw1000_ops_rx_read,
	.tx_timestamp = dw1000_ops_tx_timestamp,
	.rx_timestamp = dw1000_ops_rx_timestamp,
};

struct radio dw1000_radio(struct dw1000_dev *dev)
{
	return (struct radio){.ops = &dw1000_radio_ops, .user = dev};
}
