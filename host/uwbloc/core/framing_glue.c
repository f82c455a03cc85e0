/* Headers of the serial framing for the cffi wrappers of framing_cdef.h. */
#include "uwbloc/cobs.h"
#include "uwbloc/crc16.h"
#include "uwbloc/serial_frame.h"
