/* param_table.h — the firmware's tunable parameters (MAVLink parameter protocol).
 * The table itself is generated from the [[tunable]] section of
 * host/aerohook/data/params.toml (tools/gen_param_table.py -> build/gen/param_table.c);
 * indices, count and table hash come from build/gen/param_ids.h. C and C++. */
#ifndef AH_FW_PARAM_TABLE_H
#define AH_FW_PARAM_TABLE_H

#include <stdint.h>

#include "param_ids.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char name[17];           /* MAVLink param_id, <= 16 chars, NUL-padded: mavgen packers copy 16 bytes */
    uint8_t type;            /* MAV_PARAM_TYPE: 1 UINT8, 6 INT32, 9 REAL32 */
    uint8_t usb_only;        /* 1: the radio may read but not set it */
    const char *unit;
    float min, max, def;     /* range and default, in the parameter's unit */
    const char *description;
    const int32_t *values;   /* integer parameters: the only values allowed (e.g. line rates), or 0 */
    uint8_t n_values;
} ah_param_def_t;

extern const ah_param_def_t ah_param_table[AH_PARAM_COUNT];

#ifdef __cplusplus
}
#endif

#endif
