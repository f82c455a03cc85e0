/* Every public header of the portable core, for tools that want all of it (the cffi build). */
#ifndef UWBLOC_CORE_ALL_H
#define UWBLOC_CORE_ALL_H

#include "uwbloc/port.h"
#include "uwbloc/proto/proto_common.h"
#include "uwbloc/proto/proto_uwb.h"
#include "uwbloc/proto/proto_app.h"
#include "uwbloc/proto/proto_serial.h"
#include "uwbloc/address.h"
#include "uwbloc/radio.h"
#include "uwbloc/twr.h"
#include "uwbloc/tdma.h"
#include "uwbloc/dist_table.h"
#include "uwbloc/twr_initiator.h"
#include "uwbloc/tag_engine.h"
#include "uwbloc/localize_engine.h"
#include "uwbloc/anchor_engine.h"
#include "uwbloc/base_bridge.h"
#include "uwbloc/app_server.h"
#include "uwbloc/tdoa_clock.h"
#include "uwbloc/tdoa_table.h"
#include "uwbloc/tdoa_anchor.h"
#include "uwbloc/tdoa_tag.h"
#include "uwbloc/tdoa_app.h"
#include "uwbloc/tag_node.h"

#endif
