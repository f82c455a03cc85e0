/* The core's tdoa_app.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tdoa_app.c"
