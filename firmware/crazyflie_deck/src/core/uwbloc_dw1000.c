/* The core's dw1000.c, built as part of the app (see Kbuild). */
#include "../../../common/src/dw1000.c"
