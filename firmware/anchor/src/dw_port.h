/* The DW1000 driver's SPI ops on this board (SPI1, CS on PB6, RSTn on PA8). */
#ifndef ANCHOR_DW_PORT_H
#define ANCHOR_DW_PORT_H

#include "uwbloc/dw1000.h"

const struct dw1000_spi_ops *dw_port_ops(void);

#endif
