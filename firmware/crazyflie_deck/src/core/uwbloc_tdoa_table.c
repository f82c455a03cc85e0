/* The core's tdoa_table.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tdoa_table.c"
