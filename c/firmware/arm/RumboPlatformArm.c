/**
 * @file RumboPlatformArm.c
 * @brief The test runner's target functions on a Cortex-M under qemu-system-arm:
 * semihosting for the vector stream (the file RumboVectors.bin in qemu's working
 * directory), the text output and the exit status; SysTick for the instruction count.
 *
 * qemu does not model the DWT cycle counter. Run with -icount shift=N, each instruction
 * advances the virtual clock by 2^N ns, and SysTick, on the processor clock, counts that
 * time: instructions = ticks × tick period / 2^N, given to this file as the fraction
 * RUMBO_PLATFORM_INSTRUCTIONS_PER_TICK (numerator, denominator) by the build.
 */

//------------------------------------------------------------------------------
// Includes

#include "../RumboPlatform.h"

//------------------------------------------------------------------------------
// Definitions

#ifndef RUMBO_PLATFORM_TICK_NUMERATOR
#define RUMBO_PLATFORM_TICK_NUMERATOR (1u)
#define RUMBO_PLATFORM_TICK_DENOMINATOR (1u)
#endif

/**
 * @brief Semihosting operations (ARM's "Semihosting for AArch32 and AArch64").
 */
#define SYS_OPEN (0x01)
#define SYS_WRITE0 (0x04)
#define SYS_READ (0x06)
#define SYS_EXIT (0x18)
#define ADP_STOPPED_APPLICATION_EXIT (0x20026)
#define ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN (0x20023)

/**
 * @brief SysTick registers: control and status, reload value, current value.
 */
#define SYST_CSR (*(volatile uint32_t *) 0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *) 0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *) 0xE000E018u)
#define SYSTICK_RELOAD (0x00FFFFFFu)

//------------------------------------------------------------------------------
// Variables

/**
 * @brief SysTick wraps (of 2^24 ticks), counted by RumboPlatformSysTick; the stream's
 * semihosting handle. The only state of the test runner outside main's stack.
 */
static volatile uint32_t wraps;
static int stream = -1;

//------------------------------------------------------------------------------
// Function declarations

void RumboPlatformSysTick(void);

//------------------------------------------------------------------------------
// Functions

static int Semihost(const int operation, const void *const parameter) {
    register int r0 __asm__("r0") = operation;
    register const void *r1 __asm__("r1") = parameter;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/**
 * @brief Opens the stream and starts SysTick free-running on the processor clock, its
 * wraps counted by an interrupt.
 */
void RumboPlatformInitialise(void) {
    static const char path[] = "RumboVectors.bin";
    const uint32_t open[3] = {(uint32_t) path, 1u, sizeof(path) - 1}; // mode 1: "rb"
    stream = Semihost(SYS_OPEN, open);
    SYST_RVR = SYSTICK_RELOAD;
    SYST_CVR = 0;
    SYST_CSR = 0x7u; // enable, interrupt, processor clock
    while (SYST_CVR == 0) { // until the first reload
    }
    wraps = 0;
}

int RumboPlatformRead(void *const destination, const size_t size) {
    if (stream < 0) {
        return 0;
    }
    const uint32_t read[3] = {(uint32_t) stream, (uint32_t) destination, (uint32_t) size};
    return Semihost(SYS_READ, read) == 0; // the number of bytes not read
}

void RumboPlatformWrite(const char *const text) {
    (void) Semihost(SYS_WRITE0, text);
}

void RumboPlatformSysTick(void) {
    wraps = wraps + 1u;
}

/**
 * @brief Instructions executed so far (low 32 bits), from SysTick's ticks.
 */
uint32_t RumboPlatformCycles(void) {
    uint32_t before, value, after;
    do {
        before = wraps;
        value = SYST_CVR;
        after = wraps;
    } while (before != after);
    const uint64_t ticks = ((uint64_t) before << 24) + (SYSTICK_RELOAD - value);
    return (uint32_t) ((ticks * RUMBO_PLATFORM_TICK_NUMERATOR) / RUMBO_PLATFORM_TICK_DENOMINATOR);
}

void RumboPlatformExit(const int status) {
    (void) Semihost(SYS_EXIT, (const void *) (uintptr_t) ((status == 0) ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN));
    for (;;) {
    }
}

//------------------------------------------------------------------------------
// End of file
