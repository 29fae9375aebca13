// flashmem.h — AH_FLASHMEM marks a function that runs rarely (boot, chip
// identification and set-up, calibration solves, parameter, mission and command
// handlers of the ground station) so that the Teensy runs it from flash, executed in
// place through the Cortex-M7's instruction cache, instead of from ITCM.
//
// Why: the i.MX RT1062 splits its 512 KiB FlexRAM into 32 KiB banks, each either ITCM
// (code) or DTCM (data and the stack); the start-up code gives the ITCM as many banks
// as the code needs (imxrt1062.ld: _itcm_block_count). Every bank the hot code does
// not need is 32 KiB more stack. The section is the one of the Teensyduino core's
// FLASHMEM (the linker script places *(.flashmem*) in flash); each function gets a
// section of its own (__COUNTER__), so --gc-sections still drops one nobody calls.
//
// Only for code off the 1 kHz path, or called on it only to return at once when nothing
// is pending (the ground station's identity and mission replies): the flash code is
// all the 32 KiB instruction cache holds, so those few lines stay in it, and a miss
// costs a flash read.
// Host builds (the SITL library, tests): nothing.
#pragma once

#if defined(AH_TARGET_TEENSY)
#define AH_FLASHMEM_STR2(x) #x
#define AH_FLASHMEM_STR(x) AH_FLASHMEM_STR2(x)
#define AH_FLASHMEM __attribute__((section(".flashmem.ah" AH_FLASHMEM_STR(__COUNTER__))))
#else
#define AH_FLASHMEM
#endif
