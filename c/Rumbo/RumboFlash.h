/**
 * @file RumboFlash.h
 * @brief Internal to the library (Rumbo.h does not include it): constant tables in flash.
 * avr-gcc keeps `const` data in RAM (copied there at start-up) unless it is marked
 * PROGMEM and read with the pgm_read_* functions; elsewhere constants already stay in
 * flash and the macros are plain reads. Declare a table `static const float name[] RUMBO_FLASH`
 * and read its entries with RumboFlashFloat(&name[i]) or RumboFlashByte(&name[i]).
 */

#ifndef RUMBO_FLASH_H
#define RUMBO_FLASH_H

//------------------------------------------------------------------------------
// Includes

#if defined(__AVR__)
#include <avr/pgmspace.h>
#endif

//------------------------------------------------------------------------------
// Definitions

#if defined(__AVR__)
#define RUMBO_FLASH PROGMEM
#define RumboFlashFloat(address) (pgm_read_float(address))
#define RumboFlashByte(address) ((unsigned char) pgm_read_byte(address))
#else
#define RUMBO_FLASH
#define RumboFlashFloat(address) (*(address))
#define RumboFlashByte(address) (*(address))
#endif

/**
 * @brief Keeps a function out of line (GCC and Clang), so that its locals do not add to
 * its caller's frame: the deepest stack is then the deepest chain, not the sum of all steps.
 */
#if defined(__GNUC__)
#define RUMBO_NOT_INLINED __attribute__((noinline))
#else
#define RUMBO_NOT_INLINED
#endif

#endif

//------------------------------------------------------------------------------
// End of file
