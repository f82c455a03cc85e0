/* The core's twr.c, built as part of the app (see Kbuild). */
#include "../../../common/src/twr.c"
