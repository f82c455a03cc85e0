/* The core's tdoa_clock.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tdoa_clock.c"
