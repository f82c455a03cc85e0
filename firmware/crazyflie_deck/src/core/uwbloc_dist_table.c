/* The core's dist_table.c, built as part of the app (see Kbuild). */
#include "../../../common/src/dist_table.c"
