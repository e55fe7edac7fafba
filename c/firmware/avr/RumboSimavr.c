/**
 * @file RumboSimavr.c
 * @brief Host program: runs an AVR firmware image in simavr (cycle-accurate), feeds a
 * file to its UART0 input, copies its UART0 output to stdout, and serves simavr's cycle
 * counter through GPIOR0 (a write latches the 32-bit count, then four reads return it,
 * least significant byte first).
 *
 * Usage: RumboSimavr MCU FREQUENCY FIRMWARE.elf [INPUT] [--pty LINK]
 * With --pty the UART output also goes to a new pseudo-terminal (raw, as a USB serial
 * adapter's port), LINK a symbolic link to it: "rumbo record --port LINK" reads the
 * simulated board as it would read the real one. Writes block while the terminal's
 * buffer is full, so the simulation waits for its reader.
 * Exit status: 0 when the firmware stops (exit() or sleep with interrupts disabled),
 * 1 when it crashes or runs past the cycle limit, 2 on a usage or file error.
 */

//------------------------------------------------------------------------------
// Includes

#define _DEFAULT_SOURCE // posix_openpt, grantpt, unlockpt, ptsname, cfmakeraw, symlink
#define _XOPEN_SOURCE 600
#include <fcntl.h>
#include <poll.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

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
    int terminal; // the pseudo-terminal's master side, or -1
} Harness;

//------------------------------------------------------------------------------
// Functions

static void Log(avr_t *const avr, const int level, const char *const format, va_list arguments) {
    (void) avr;
    if (level <= LOG_ERROR) { // not the loader's "Loaded ..." lines: stdout is the firmware's
        vfprintf(stderr, format, arguments);
    }
}

/**
 * @brief Returns 1 while a reader has the pseudo-terminal's slave side open.
 */
static int TerminalHasReader(const int terminal) {
    struct pollfd descriptor = {.fd = terminal, .events = POLLOUT, .revents = 0};
    return (poll(&descriptor, 1, 0) >= 0) && ((descriptor.revents & POLLHUP) == 0);
}

static void Output(struct avr_irq_t *const irq, const uint32_t value, void *const parameter) {
    (void) irq;
    Harness *const harness = parameter;
    putchar((int) (value & 0xFF));
    if (harness->terminal >= 0) {
        const unsigned char byte = (unsigned char) (value & 0xFF);
        while (write(harness->terminal, &byte, 1) != 1) { // waits while the reader lags
            if (TerminalHasReader(harness->terminal) == 0) {
                harness->terminal = -1; // the reader has gone: the rest only to stdout
                break;
            }
            struct pollfd descriptor = {.fd = harness->terminal, .events = POLLOUT, .revents = 0};
            (void) poll(&descriptor, 1, 100);
        }
    }
}

/**
 * @brief Waits up to seconds for the reader to open (wanted 1) or close (0) the terminal.
 */
static void WaitForReader(const int terminal, const int wanted, const int seconds) {
    for (int step = 0; (step < seconds * 20) && (TerminalHasReader(terminal) != wanted); step++) {
        usleep(50000);
    }
}

/**
 * @brief Opens a raw pseudo-terminal and links LINK to its slave side (kept open here, so
 * that the output buffers until a reader opens it). Returns the master side, or -1.
 */
static int OpenTerminal(const char *const link) {
    const int master = posix_openpt(O_RDWR | O_NOCTTY);
    if ((master < 0) || (grantpt(master) != 0) || (unlockpt(master) != 0)) {
        return -1;
    }
    const char *const name = ptsname(master);
    const int slave = (name == NULL) ? -1 : open(name, O_RDWR | O_NOCTTY);
    struct termios settings;
    if ((slave < 0) || (tcgetattr(slave, &settings) != 0)) {
        return -1;
    }
    cfmakeraw(&settings); // no echo, no line editing: a serial port's bytes
    cfsetispeed(&settings, B115200);
    cfsetospeed(&settings, B115200);
    if (tcsetattr(slave, TCSANOW, &settings) != 0) {
        return -1;
    }
    close(slave); // the settings stay with the terminal; no reader until one opens it
    if (fcntl(master, F_SETFL, O_NONBLOCK) != 0) {
        return -1;
    }
    unlink(link);
    if (symlink(name, link) != 0) {
        return -1;
    }
    return master;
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
    Harness harness = {0};
    harness.terminal = -1;
    int arguments = argc;
    if ((argc >= 6) && (strcmp(argv[argc - 2], "--pty") == 0)) {
        harness.terminal = OpenTerminal(argv[argc - 1]);
        if (harness.terminal < 0) {
            fprintf(stderr, "RumboSimavr: cannot open a pseudo-terminal at %s\n", argv[argc - 1]);
            return 2;
        }
        arguments -= 2;
    }
    if ((arguments != 4) && (arguments != 5)) {
        fprintf(stderr, "usage: RumboSimavr MCU FREQUENCY FIRMWARE.elf [INPUT] [--pty LINK]\n");
        return 2;
    }
    if ((arguments == 5) && (strcmp(argv[4], "-") != 0)) {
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

    if (harness.terminal >= 0) { // the board starts when its reader is there, as one plugged in
        WaitForReader(harness.terminal, 1, 60);
        usleep(500000); // and has flushed its input, as rumbo record does after opening
    }
    int state = cpu_Running;
    while ((state != cpu_Done) && (state != cpu_Crashed) && (avr->cycle < CYCLE_LIMIT)) {
        state = avr_run(avr);
    }
    fflush(stdout);
    if (harness.terminal >= 0) { // until the reader has read what it wanted and closed the port
        WaitForReader(harness.terminal, 0, 30);
    }
    if (state != cpu_Done) {
        fprintf(stderr, "RumboSimavr: %s after %llu cycles\n", (state == cpu_Crashed) ? "crashed" : "cycle limit reached", (unsigned long long) avr->cycle);
        return 1;
    }
    return 0;
}

//------------------------------------------------------------------------------
// End of file
