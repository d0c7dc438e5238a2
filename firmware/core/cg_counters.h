/* cg_counters.h - the device's read-only counters (ids CG_CID_*, cg_counters.csv), read
 * over the protocol like parameters: what a host needs to see a lossy link or a refused
 * command without the simulator's ground truth. */
#ifndef CG_COUNTERS_H
#define CG_COUNTERS_H

#include <stdint.h>

#include "cg_device.h"

/* The counter `id` of d into *value: CG_PARAM_OK, or CG_PARAM_EUNKNOWN (no such counter). */
int cg_counter_read(const cg_device *d, uint16_t id, uint32_t *value);

#endif /* CG_COUNTERS_H */
