/* The core's twr_initiator.c, built as part of the app (see Kbuild). */
#include "../../../common/src/twr_initiator.c"
