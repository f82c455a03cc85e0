/* DW1000 register map: the register files, sub-registers, bits and tuning values the driver
 * uses. Section numbers refer to the Decawave DW1000 User Manual v2.12 (chapter 7 for the
 * registers, 2.5.5 for the values that must be changed from their reset defaults). The
 * Python register model (tests/firmware/dw1000_model.py) carries its own, independent copy
 * of this map, so a wrong number here shows up as a rejected access in the tests. */
#ifndef UWBLOC_DW1000_REGS_H
#define UWBLOC_DW1000_REGS_H

/* --- SPI transaction header (2.2.1, SPI transaction formats): 1 to 3 octets before the data. */
#define DW1000_SPI_WRITE       0x80u   /* octet 0 bit 7: 1 = write, 0 = read */
#define DW1000_SPI_SUB         0x40u   /* octet 0 bit 6: a sub-index follows */
#define DW1000_SPI_REG_MASK    0x3Fu   /* octet 0 bits 5..0: register file id */
#define DW1000_SPI_EXT         0x80u   /* octet 1 bit 7: an extended (third) octet follows */
#define DW1000_SPI_SUB_LO_MASK 0x7Fu   /* octet 1 bits 6..0: sub-address bits 6..0 */
#define DW1000_SPI_SUB_MAX     0x7FFFu /* octet 2 carries sub-address bits 14..7 */
#define DW1000_SPI_HEADER_MAX  3u

/* --- Register files (7.1, register map overview): id, and length in octets. */
#define DW1000_REG_DEV_ID     0x00u /* 4, RO: 0xDECA0130 */
#define DW1000_REG_EUI        0x01u /* 8 */
#define DW1000_REG_PANADR     0x03u /* 4: short address (15:0), PAN id (31:16) */
#define DW1000_REG_SYS_CFG    0x04u /* 4 */
#define DW1000_REG_SYS_TIME   0x06u /* 5, RO */
#define DW1000_REG_TX_FCTRL   0x08u /* 5 */
#define DW1000_REG_TX_BUFFER  0x09u /* 1024, WO */
#define DW1000_REG_DX_TIME    0x0Au /* 5 */
#define DW1000_REG_RX_FWTO    0x0Cu /* 2 */
#define DW1000_REG_SYS_CTRL   0x0Du /* 4, self-clearing commands */
#define DW1000_REG_SYS_MASK   0x0Eu /* 4 */
#define DW1000_REG_SYS_STATUS 0x0Fu /* 5, write 1 to clear */
#define DW1000_REG_RX_FINFO   0x10u /* 4, RO */
#define DW1000_REG_RX_BUFFER  0x11u /* 1024, RO */
#define DW1000_REG_RX_TIME    0x15u /* 14, RO: RX_STAMP at 0 (5 octets) */
#define DW1000_REG_TX_TIME    0x17u /* 10, RO: TX_STAMP at 0 (5 octets) */
#define DW1000_REG_TX_ANTD    0x18u /* 2 */
#define DW1000_REG_TX_POWER   0x1Eu /* 4 */
#define DW1000_REG_CHAN_CTRL  0x1Fu /* 4 */
#define DW1000_REG_AGC_CTRL   0x23u
#define DW1000_REG_EXT_SYNC   0x24u
#define DW1000_REG_DRX_CONF   0x27u
#define DW1000_REG_RF_CONF    0x28u
#define DW1000_REG_TX_CAL     0x2Au
#define DW1000_REG_FS_CTRL    0x2Bu
#define DW1000_REG_OTP_IF     0x2Du
#define DW1000_REG_LDE_IF     0x2Eu
#define DW1000_REG_PMSC       0x36u

#define DW1000_LEN_DEV_ID     4u
#define DW1000_LEN_SYS_STATUS 5u
#define DW1000_LEN_TIMESTAMP  5u
#define DW1000_LEN_BUFFER     1024u

#define DW1000_DEV_ID_VALUE 0xDECA0130u /* RIDTAG 0xDECA, model 0x01, version 3, revision 0 */

/* --- Sub-registers (offset within their register file) and their lengths. */
#define DW1000_SUB_AGC_TUNE1   0x04u /* AGC_CTRL (7.2.36), 2 */
#define DW1000_SUB_EC_CTRL     0x00u /* EXT_SYNC (7.2.37.1), 4 */
#define DW1000_SUB_AGC_TUNE2   0x0Cu /* 4 */
#define DW1000_SUB_DRX_TUNE0B  0x02u /* 7.2.40.2, 2 */
#define DW1000_SUB_DRX_TUNE1A  0x04u /* 7.2.40.3, 2 */
#define DW1000_SUB_DRX_TUNE1B  0x06u /* 7.2.40.4, 2 */
#define DW1000_SUB_DRX_TUNE2   0x08u /* 7.2.40.5, 4 */
#define DW1000_SUB_DRX_TUNE4H  0x26u /* 7.2.40.10, 2 */
#define DW1000_SUB_RF_RXCTRLH  0x0Bu /* RF_CONF (7.2.41), 1 */
#define DW1000_SUB_RF_TXCTRL   0x0Cu /* 4 */
#define DW1000_SUB_TC_PGDELAY  0x0Bu /* TX_CAL (7.2.43), 1 */
#define DW1000_SUB_FS_PLLCFG   0x07u /* FS_CTRL (7.2.44), 4 */
#define DW1000_SUB_FS_PLLTUNE  0x0Bu /* 1 */
#define DW1000_SUB_FS_XTALT    0x0Eu /* 1 */
#define DW1000_SUB_OTP_ADDR    0x04u /* OTP_IF (7.2.46), 2 */
#define DW1000_SUB_OTP_CTRL    0x06u /* 2 */
#define DW1000_SUB_OTP_RDAT    0x0Au /* 4 */
#define DW1000_SUB_OTP_SF      0x12u /* 1 */
#define DW1000_SUB_LDE_CFG1    0x0806u /* LDE_IF (7.2.47), 1; needs the 3-octet header */
#define DW1000_SUB_LDE_RXANTD  0x1804u /* 2 */
#define DW1000_SUB_LDE_CFG2    0x1806u /* 2 */
#define DW1000_SUB_LDE_REPC    0x2804u /* 2 */
#define DW1000_SUB_PMSC_CTRL0  0x00u /* PMSC (7.2.50), 4 */
#define DW1000_SUB_PMSC_SOFTRESET 0x03u /* PMSC_CTRL0 octet 3: SOFTRESET in bits 7..4 */

/* --- SYS_CFG bits (7.2.6) */
#define DW1000_SYS_CFG_HIRQ_POL (1u << 9)  /* IRQ pin active high */
#define DW1000_SYS_CFG_DIS_DRXB (1u << 12) /* single receive buffer */
#define DW1000_SYS_CFG_DIS_STXP (1u << 18) /* no smart TX power */
#define DW1000_SYS_CFG_RXWTOE   (1u << 28) /* frame wait timeout enable */
#define DW1000_SYS_CFG_RXAUTR   (1u << 29) /* receiver auto re-enable (not used) */

/* --- TX_FCTRL fields (7.2.10) */
#define DW1000_TX_FCTRL_TFLEN_MASK 0x3FFu       /* TFLEN + TFLE: frame length incl. FCS */
#define DW1000_TX_FCTRL_TXBR_6M8   (2u << 13)
#define DW1000_TX_FCTRL_TXPRF_64M  (2u << 16)
#define DW1000_TX_FCTRL_PSR_128    (0x5u << 18) /* TXPSR = 01, PE = 01: 128 symbols */

/* --- SYS_CTRL bits (7.2.15) */
#define DW1000_SYS_CTRL_TXSTRT    (1u << 1)
#define DW1000_SYS_CTRL_TXDLYS    (1u << 2)
#define DW1000_SYS_CTRL_TRXOFF    (1u << 6)
#define DW1000_SYS_CTRL_WAIT4RESP (1u << 7)
#define DW1000_SYS_CTRL_RXENAB    (1u << 8)

/* --- SYS_STATUS / SYS_MASK bits (7.2.17, 7.2.16: same positions below bit 32) */
#define DW1000_SYS_STATUS_IRQS    (1u << 0)
#define DW1000_SYS_STATUS_CPLOCK  (1u << 1)
#define DW1000_SYS_STATUS_TXFRB   (1u << 4)
#define DW1000_SYS_STATUS_TXPRS   (1u << 5)
#define DW1000_SYS_STATUS_TXPHS   (1u << 6)
#define DW1000_SYS_STATUS_TXFRS   (1u << 7)
#define DW1000_SYS_STATUS_RXPRD   (1u << 8)
#define DW1000_SYS_STATUS_RXSFDD  (1u << 9)
#define DW1000_SYS_STATUS_LDEDONE (1u << 10)
#define DW1000_SYS_STATUS_RXPHD   (1u << 11)
#define DW1000_SYS_STATUS_RXPHE   (1u << 12)
#define DW1000_SYS_STATUS_RXDFR   (1u << 13)
#define DW1000_SYS_STATUS_RXFCG   (1u << 14)
#define DW1000_SYS_STATUS_RXFCE   (1u << 15)
#define DW1000_SYS_STATUS_RXRFSL  (1u << 16)
#define DW1000_SYS_STATUS_RXRFTO  (1u << 17)
#define DW1000_SYS_STATUS_LDEERR  (1u << 18)
#define DW1000_SYS_STATUS_RXOVRR  (1u << 20)
#define DW1000_SYS_STATUS_RXPTO   (1u << 21)
#define DW1000_SYS_STATUS_RXSFDTO (1u << 26)
#define DW1000_SYS_STATUS_HPDWARN (1u << 27)
#define DW1000_SYS_STATUS_AFFREJ  (1u << 29)

#define DW1000_SYS_STATUS_ALL_TX                                                              \
	(DW1000_SYS_STATUS_TXFRB | DW1000_SYS_STATUS_TXPRS | DW1000_SYS_STATUS_TXPHS |         \
	 DW1000_SYS_STATUS_TXFRS)
#define DW1000_SYS_STATUS_RX_GOOD                                                             \
	(DW1000_SYS_STATUS_RXPRD | DW1000_SYS_STATUS_RXSFDD | DW1000_SYS_STATUS_LDEDONE |      \
	 DW1000_SYS_STATUS_RXPHD | DW1000_SYS_STATUS_RXDFR | DW1000_SYS_STATUS_RXFCG)
#define DW1000_SYS_STATUS_RX_ERR                                                              \
	(DW1000_SYS_STATUS_RXPHE | DW1000_SYS_STATUS_RXFCE | DW1000_SYS_STATUS_RXRFSL |        \
	 DW1000_SYS_STATUS_RXSFDTO | DW1000_SYS_STATUS_AFFREJ | DW1000_SYS_STATUS_LDEERR |     \
	 DW1000_SYS_STATUS_RXOVRR)
#define DW1000_SYS_STATUS_RX_TO (DW1000_SYS_STATUS_RXRFTO | DW1000_SYS_STATUS_RXPTO)

/* --- RX_FINFO (7.2.18): RXFLEN + RXFLE, the received length including the FCS */
#define DW1000_RX_FINFO_LEN_MASK 0x3FFu

/* --- CHAN_CTRL fields (7.2.32) */
#define DW1000_CHAN_CTRL_TX_CHAN_SHIFT 0u
#define DW1000_CHAN_CTRL_RX_CHAN_SHIFT 4u
#define DW1000_CHAN_CTRL_DWSFD         (1u << 17) /* Decawave SFD: off, standard SFD used */
#define DW1000_CHAN_CTRL_RXPRF_64M     (2u << 18)
#define DW1000_CHAN_CTRL_TX_PCODE_SHIFT 22u
#define DW1000_CHAN_CTRL_RX_PCODE_SHIFT 27u

/* --- EC_CTRL bits (7.2.37.1) */
#define DW1000_EC_CTRL_PLLLDT (1u << 2) /* clock PLL lock detect tune: CPLOCK is reliable only with it */

/* --- PMSC_CTRL0 values (7.2.50; the LDE load sequence of 2.5.5, LDELOAD) */
#define DW1000_PMSC_CTRL0_SYSCLK_XTI 0x0001u /* SYSCLKS = 01: force the 19.2 MHz crystal */
#define DW1000_PMSC_CTRL0_LDE_PREP   0x0301u /* XTI clock + the clocks the LDE load needs */
#define DW1000_PMSC_CTRL0_LDE_DONE   0x0200u /* back to automatic clock selection */
#define DW1000_PMSC_SOFTRESET_ALL    0x00u   /* octet 3: hold every block in reset */
#define DW1000_PMSC_SOFTRESET_RX     0xE0u   /* octet 3: hold the receiver in reset */
#define DW1000_PMSC_SOFTRESET_CLEAR  0xF0u   /* octet 3: release */

/* --- OTP_CTRL and OTP_SF bits (7.2.46); OTP words (chapter 6, OTP memory map) */
#define DW1000_OTP_CTRL_OTPRDEN 0x0001u
#define DW1000_OTP_CTRL_OTPREAD 0x0002u
#define DW1000_OTP_CTRL_LDELOAD 0x8000u
#define DW1000_OTP_SF_LDO_KICK  0x02u
#define DW1000_OTP_ADDR_LDOTUNE 0x004u
#define DW1000_OTP_ADDR_XTAL    0x01Eu

/* --- Mode-dependent tuning values (2.5.5 and the register descriptions 7.2.36-7.2.47).
 * This driver runs one mode: PRF 64 MHz, 6.8 Mbps, 128-symbol preamble, PAC 8, standard SFD. */
#define DW1000_AGC_TUNE1_PRF64    0x889Bu
#define DW1000_AGC_TUNE2_VALUE    0x2502A907u
#define DW1000_DRX_TUNE0B_6M8_STD 0x0001u
#define DW1000_DRX_TUNE1A_PRF64   0x008Du
#define DW1000_DRX_TUNE1B_6M8_128 0x0020u /* preamble 128..1024 at 850 kbps / 6.8 Mbps */
#define DW1000_DRX_TUNE2_PAC8_64  0x313B006Bu
#define DW1000_DRX_TUNE4H_PRE128  0x0028u /* any preamble longer than 64 */
#define DW1000_LDE_CFG1_VALUE     0x6Du   /* NTM = 13, PMULT = 3 (2.5.5) */
#define DW1000_LDE_CFG2_PRF64     0x0607u
#define DW1000_RF_RXCTRLH_NARROW  0xD8u   /* channels 1, 2, 3, 5 */
#define DW1000_RF_RXCTRLH_WIDE    0xBCu   /* channels 4, 7 */
#define DW1000_FS_XTALT_HIGH_BITS 0x60u   /* bits 7..5 of FS_XTALT must be 011 */
#define DW1000_FS_XTALT_MIDRANGE  0x10u   /* trim when the OTP holds none */

/* RX_FWTO counts units of 512 / 499.2 MHz = 1.0256 us: units = us * 39 / 40 exactly. */
#define DW1000_FWTO_UNITS_PER_40US 39u
#define DW1000_FWTO_MAX 0xFFFFu

#endif
