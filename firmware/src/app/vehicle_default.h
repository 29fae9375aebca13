// vehicle_default.h — the compiled-in vehicle parameters. The definition is
// generated at build time from host/aerohook/data/params.toml (tools/gen_params_c.py).
#pragma once

#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

void ah_vehicle_default(ah_vehicle_t *p);

#ifdef __cplusplus
}
#endif
