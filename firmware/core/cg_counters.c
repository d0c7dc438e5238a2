/* cg_counters.c - the values behind the counter ids of cg_counters.csv. */
#include "cg_counters.h"

#include "cg_params.h"

int cg_counter_read(const cg_device *d, uint16_t id, uint32_t *value)
{
    uint32_t v;
    switch (id) {
    case CG_CID_TICK_COUNT: v = d->tick_count; break;
    case CG_CID_SERIAL_RX_FRAMES: v = d->serial.base.rx_frames; break;
    case CG_CID_SERIAL_RX_DROPPED: v = d->serial.base.rx_dropped; break;
    case CG_CID_SERIAL_TX_FRAMES: v = d->serial.base.tx_frames; break;
    case CG_CID_SERIAL_TX_DROPPED: v = d->serial.base.tx_dropped; break;
    case CG_CID_CAN_RX_FRAMES: v = d->can.base.rx_frames; break;
    case CG_CID_CAN_RX_DROPPED: v = d->can.base.rx_dropped; break;
    case CG_CID_CAN_TX_FRAMES: v = d->can.base.tx_frames; break;
    case CG_CID_CAN_TX_DROPPED: v = d->can.base.tx_dropped; break;
    case CG_CID_RX_BAD: v = d->rx_bad; break;
    case CG_CID_RX_IGNORED: v = d->rx_ignored; break;
    case CG_CID_REFUSED_NOT_OWNER: v = d->owner.refused; break;
    case CG_CID_FAULT_COUNT: v = d->fault_count; break;
    case CG_CID_HOST_GAP_MAX_US: v = d->host_gap_max_us; break;
    default: return CG_PARAM_EUNKNOWN;
    }
    *value = v;
    return CG_PARAM_OK;
}
