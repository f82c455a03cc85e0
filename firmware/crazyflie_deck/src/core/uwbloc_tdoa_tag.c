/* The core's tdoa_tag.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tdoa_tag.c"
