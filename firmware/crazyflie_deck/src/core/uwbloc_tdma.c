/* The core's tdma.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tdma.c"
