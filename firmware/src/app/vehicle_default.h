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

// A part's configuration (dxl::ChainConfig, esc::EscConfig) as the compiled-in vehicle
// sets it: the part's defaults, then its apply_vehicle (found by argument lookup).
template <class Config>
Config config_from_default_vehicle()
{
    ah_vehicle_t v;
    ah_vehicle_default(&v);
    Config c;
    apply_vehicle(c, v);
    return c;
}
#endif
