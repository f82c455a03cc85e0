/* The core's app_server.c, built as part of the app (see Kbuild). */
#include "../../../common/src/app_server.c"
