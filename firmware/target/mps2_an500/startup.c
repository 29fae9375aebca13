/* startup.c — bare-metal start for qemu's mps2-an500 (Cortex-M7): vector table,
 * FPU enable, .data/.bss init, newlib semihosting, main(), then a semihosting exit
 * whose code qemu returns to the shell (0 on success, 1 on failure).
 *
 * The SysTick counter gives benchmarks an instruction count: under
 * `qemu -icount shift=0` every instruction advances virtual time by 1 ns, so the
 * ticks of a calibrated SysTick are a fixed multiple of executed instructions. */
#include <stdint.h>

extern int main(void);
extern void initialise_monitor_handles(void);
extern void __libc_init_array(void);
extern uint32_t __data_load, __data_start, __data_end, __bss_start__, __bss_end__, __stack_top;

void ah_reset_handler(void);
void ah_default_handler(void);
void ah_systick_handler(void);
void ah_semihost_exit(int code);

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* Addresses as integers: ISO C has no conversion between object and function pointers. */
#define AH_VEC(fn) ((uintptr_t)(fn))
__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[16] = {
    (uintptr_t)&__stack_top, AH_VEC(ah_reset_handler), AH_VEC(ah_default_handler), AH_VEC(ah_default_handler),
    AH_VEC(ah_default_handler), AH_VEC(ah_default_handler), AH_VEC(ah_default_handler), 0, 0, 0, 0,
    AH_VEC(ah_default_handler), AH_VEC(ah_default_handler), 0, AH_VEC(ah_default_handler), AH_VEC(ah_systick_handler),
};

static volatile uint32_t systick_wraps;

void ah_systick_handler(void) { ++systick_wraps; }

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void ah_semihost_exit(int code)
{
    /* SYS_EXIT (0x18): ADP_Stopped_ApplicationExit -> qemu exits 0, any other reason -> 1 */
    semihost(0x18, (const void *)(uintptr_t)(code == 0 ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

void ah_default_handler(void)
{
    ah_semihost_exit(3);
}

/* Ticks since start: 24-bit down counter plus wrap count. */
unsigned long long ah_target_ticks(void)
{
    uint32_t w1, w2, cv;
    do {
        w1 = systick_wraps;
        cv = SYST_CVR;
        w2 = systick_wraps;
    } while (w1 != w2);
    return (unsigned long long)w1 * 0x1000000ull + (0xFFFFFFu - cv);
}

void ah_reset_handler(void)
{
    uint32_t *src = &__data_load, *dst = &__data_start;
    SCB_CPACR |= (0xFu << 20); /* CP10, CP11 full access: the double-precision FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    while (dst < &__data_end) *dst++ = *src++;
    for (dst = &__bss_start__; dst < &__bss_end__; ++dst) *dst = 0;
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 7u; /* enable, interrupt, processor clock */
    initialise_monitor_handles();
    __libc_init_array();
    ah_semihost_exit(main());
}

/* -nostartfiles drops crti/crtn; newlib's __libc_init_array still calls these. */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}
