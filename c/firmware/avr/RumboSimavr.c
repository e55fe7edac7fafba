/**
 * @file RumboSimavr.c
 * @brief Host program: runs an AVR firmware image in simavr (cycle-accurate), feeds a
 * file to its UART0 input, copies its UART0 output to stdout, and serves simavr's cycle
 * counter through GPIOR0 (a write latches the 32-bit count, then four reads return it,
 * least significant byte first).
 *
 * Usage: RumboSimavr MCU FREQUENCY FIRMWARE.elf [INPUT]
 * Exit status: 0 when the firmware stops (exit() or sleep with interrupts disabled),
 * 1 when it crashes or runs past the cycle limit, 2 on a usage or file error.
 */

//------------------------------------------------------------------------------
// Includes

#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

//------------------------------------------------------------------------------
// Definitions

/**
 * @brief GPIOR0's data address on the ATmega328P and the ATmega2560.
 */
#define CYCLE_REGISTER (0x3E)

/**
 * @brief Simulated cycles after which a firmware is taken to hang (10 minutes at 16 MHz).
 */
#define CYCLE_LIMIT (16000000ULL * 600ULL)

typedef struct {
    avr_t *avr;
    avr_irq_t *input;
    const unsigned char *bytes;
    size_t length;
    size_t next;
    int paused;
    uint32_t latched;
    int byteIndex;
} Harness;

//------------------------------------------------------------------------------
// Functions

static void Log(avr_t *const avr, const int level, const char *const format, va_list arguments) {
    (void) avr;
    if (level <= LOG_ERROR) { // not the loader's "Loaded ..." lines: stdout is the firmware's
        vfprintf(stderr, format, arguments);
    }
}

static void Output(struct avr_irq_t *const irq, const uint32_t value, void *const parameter) {
    (void) irq;
    (void) parameter;
    putchar((int) (value & 0xFF));
}

static void Resume(struct avr_irq_t *const irq, const uint32_t value, void *const parameter) {
    (void) irq;
    (void) value;
    Harness *const harness = parameter;
    harness->paused = 0;
    while ((harness->paused == 0) && (harness->next < harness->length)) {
        avr_raise_irq(harness->input, harness->bytes[harness->next++]);
    }
}

static void Pause(struct avr_irq_t *const irq, const uint32_t value, void *const parameter) {
    (void) irq;
    (void) value;
    ((Harness *) parameter)->paused = 1;
}

static void LatchCycles(avr_t *const avr, const avr_io_addr_t address, const uint8_t value, void *const parameter) {
    (void) address;
    (void) value;
    Harness *const harness = parameter;
    harness->latched = (uint32_t) avr->cycle;
    harness->byteIndex = 0;
}

static uint8_t ReadCycles(avr_t *const avr, const avr_io_addr_t address, void *const parameter) {
    (void) avr;
    (void) address;
    Harness *const harness = parameter;
    const uint8_t byte = (uint8_t) (harness->latched >> (8 * (harness->byteIndex & 3)));
    harness->byteIndex++;
    return byte;
}

static unsigned char *ReadFile(const char *const path, size_t *const length) {
    FILE *const file = fopen(path, "rb");
    if (file == NULL) {
        return NULL;
    }
    fseek(file, 0, SEEK_END);
    const long size = ftell(file);
    fseek(file, 0, SEEK_SET);
    unsigned char *const bytes = malloc((size_t) size + 1);
    if ((bytes == NULL) || (fread(bytes, 1, (size_t) size, file) != (size_t) size)) {
        fclose(file);
        free(bytes);
        return NULL;
    }
    fclose(file);
    *length = (size_t) size;
    return bytes;
}

int main(int argc, char *argv[]) {
    if ((argc != 4) && (argc != 5)) {
        fprintf(stderr, "usage: RumboSimavr MCU FREQUENCY FIRMWARE.elf [INPUT]\n");
        return 2;
    }
    Harness harness = {0};
    if (argc == 5) {
        harness.bytes = ReadFile(argv[4], &harness.length);
        if (harness.bytes == NULL) {
            fprintf(stderr, "RumboSimavr: cannot read %s\n", argv[4]);
            return 2;
        }
    }
    avr_global_logger_set(Log);
    elf_firmware_t firmware;
    memset(&firmware, 0, sizeof(firmware));
    if (elf_read_firmware(argv[3], &firmware) != 0) {
        fprintf(stderr, "RumboSimavr: cannot read %s\n", argv[3]);
        return 2;
    }
    avr_t *const avr = avr_make_mcu_by_name(argv[1]);
    if (avr == NULL) {
        fprintf(stderr, "RumboSimavr: simavr has no %s\n", argv[1]);
        return 2;
    }
    avr_init(avr);
    firmware.frequency = (uint32_t) strtoul(argv[2], NULL, 10);
    avr_load_firmware(avr, &firmware);
    harness.avr = avr;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t) (AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP); // raw bytes, no host sleeps while the firmware polls
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    harness.input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), Output, &harness);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), Resume, &harness);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), Pause, &harness);
    avr_register_io_write(avr, CYCLE_REGISTER, LatchCycles, &harness);
    avr_register_io_read(avr, CYCLE_REGISTER, ReadCycles, &harness);

    int state = cpu_Running;
    while ((state != cpu_Done) && (state != cpu_Crashed) && (avr->cycle < CYCLE_LIMIT)) {
        state = avr_run(avr);
    }
    fflush(stdout);
    if (state != cpu_Done) {
        fprintf(stderr, "RumboSimavr: %s after %llu cycles\n", (state == cpu_Crashed) ? "crashed" : "cycle limit reached", (unsigned long long) avr->cycle);
        return 1;
    }
    return 0;
}

//------------------------------------------------------------------------------
// End of file
