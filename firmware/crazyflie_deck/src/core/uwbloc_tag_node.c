/* The core's tag_node.c, built as part of the app (see Kbuild). */
#include "../../../common/src/tag_node.c"
