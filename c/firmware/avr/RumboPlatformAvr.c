/**
 * @file RumboPlatformAvr.c
 * @brief The test runner's target functions on an AVR in simavr (c/firmware/avr/RumboSimavr.c):
 * the vector stream arrives on UART0 (polled, 2 Mbaud at 16 MHz), text leaves on it,
 * and GPIOR0 serves simavr's cycle counter.
 */

//------------------------------------------------------------------------------
// Includes

#include "../RumboPlatform.h"
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/interrupt.h>

//------------------------------------------------------------------------------
// Functions

/**
 * @brief UART0 at F_CPU / 8 (double speed, UBRR 0), 8N1, receiver and transmitter on.
 */
void RumboPlatformInitialise(void) {
    UBRR0H = 0;
    UBRR0L = 0;
    UCSR0A = (uint8_t) (1 << U2X0);
    UCSR0C = (uint8_t) ((1 << UCSZ01) | (1 << UCSZ00));
    UCSR0B = (uint8_t) ((1 << RXEN0) | (1 << TXEN0));
}

/**
 * @brief Reads size bytes of the stream. Returns 1 (the harness sends the whole file;
 * a firmware waiting past its end is stopped by the harness's cycle limit).
 */
int RumboPlatformRead(void *const destination, const size_t size) {
    uint8_t *const bytes = destination;
    for (size_t index = 0; index < size; index++) {
        while ((UCSR0A & (1 << RXC0)) == 0) {
        }
        bytes[index] = UDR0;
    }
    return 1;
}

/**
 * @brief Writes a NUL-terminated text.
 */
void RumboPlatformWrite(const char *const text) {
    for (const char *character = text; *character != '\0'; character++) {
        while ((UCSR0A & (1 << UDRE0)) == 0) {
        }
        UDR0 = (uint8_t) *character;
    }
}

/**
 * @brief simavr's cycle counter, low 32 bits: a write to GPIOR0 latches it, four reads
 * return it (RumboSimavr.c).
 */
uint32_t RumboPlatformCycles(void) {
    GPIOR0 = 0;
    const uint32_t byte0 = GPIOR0;
    const uint32_t byte1 = GPIOR0;
    const uint32_t byte2 = GPIOR0;
    const uint32_t byte3 = GPIOR0;
    return byte0 | (byte1 << 8) | (byte2 << 16) | (byte3 << 24);
}

/**
 * @brief Waits until the last byte is handed to the UART, then stops the core with
 * interrupts off (simavr ends the run).
 */
void RumboPlatformExit(const int status) {
    (void) status;
    while ((UCSR0A & (1 << UDRE0)) == 0) {
    }
    cli();
    sleep_enable();
    sleep_cpu();
    for (;;) {
    }
}

//------------------------------------------------------------------------------
// End of file
