/* The core's tag_engine.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tag_engine.c"
