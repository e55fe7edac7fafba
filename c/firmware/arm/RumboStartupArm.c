/**
 * @file RumboStartupArm.c
 * @brief Start-up of the test runner on a Cortex-M under qemu-system-arm: the vector
 * table, the reset handler (copies .data, zeroes .bss, enables the FPU where there is
 * one, runs main) and the SysTick handler that extends the counter to 32 bits.
 */

//------------------------------------------------------------------------------
// Includes

#include <stdint.h>

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief Symbols of the linker script (RumboSections.ld).
 */
extern uint32_t __data_load__, __data_start__, __data_end__, __bss_start__, __bss_end__, __stack_top__;

/**
 * @brief Coprocessor access control register: CP10 and CP11 (the FPU) full access.
 */
#define CPACR (*(volatile uint32_t *) 0xE000ED88u)

//------------------------------------------------------------------------------
// Function declarations

int main(void);
void RumboStartupReset(void);
void RumboStartupFault(void);
void RumboPlatformSysTick(void) __attribute__((weak, alias("RumboStartupIgnore")));
void RumboStartupIgnore(void);

//------------------------------------------------------------------------------
// Variables

/**
 * @brief Initial stack pointer, then the handlers: reset, NMI, hard fault, 11 reserved or
 * system handlers (faults on Cortex-M4), SysTick (exception 15).
 */
typedef struct {
    const void *stackTop;
    void (*handlers[15])(void);
} VectorTable;

__attribute__((section(".vectors"), used)) static const VectorTable vectors = {
    &__stack_top__,
    {RumboStartupReset, RumboStartupFault, RumboStartupFault, RumboStartupFault, RumboStartupFault, RumboStartupFault, 0, 0, 0, 0, RumboStartupFault,
     RumboStartupFault, 0, RumboStartupFault, RumboPlatformSysTick},
};

//------------------------------------------------------------------------------
// Functions

void RumboStartupReset(void) {
    const uint32_t *source = &__data_load__;
    for (uint32_t *destination = &__data_start__; destination < &__data_end__; destination++) {
        *destination = *source++;
    }
    for (uint32_t *destination = &__bss_start__; destination < &__bss_end__; destination++) {
        *destination = 0;
    }
#if defined(__ARM_FP)
    CPACR |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    (void) main();
    for (;;) {
    }
}

/**
 * @brief SysTick where the image has no handler (the sizing images).
 */
void RumboStartupIgnore(void) {
}

/**
 * @brief A fault: stop here (qemu runs on until the driver's time limit).
 */
void RumboStartupFault(void) {
    for (;;) {
    }
}

//------------------------------------------------------------------------------
// End of file
