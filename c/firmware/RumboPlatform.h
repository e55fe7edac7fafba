/**
 * @file RumboPlatform.h
 * @brief What the firmware test runner needs from a target: the vector stream in, text
 * out, a cycle (or instruction) counter and a way to stop. One implementation per target
 * family (avr/, arm/).
 */

#ifndef RUMBO_PLATFORM_H
#define RUMBO_PLATFORM_H

//------------------------------------------------------------------------------
// Includes

#include <stddef.h>
#include <stdint.h>

//------------------------------------------------------------------------------
// Function declarations

void RumboPlatformInitialise(void);

int RumboPlatformRead(void *const destination, const size_t size);

void RumboPlatformWrite(const char *const text);

uint32_t RumboPlatformCycles(void);

void RumboPlatformExit(const int status);

#endif

//------------------------------------------------------------------------------
// End of file
