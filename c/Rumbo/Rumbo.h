/**
 * @file Rumbo.h
 * @brief Main header file for the Rumbo library: include this one file.
 */

#ifndef RUMBO_H
#define RUMBO_H

//------------------------------------------------------------------------------
// Includes

#ifdef __cplusplus
extern "C" {
#endif

#include "RumboAttitude.h"
#include "RumboCalibration.h"
#include "RumboCoverage.h"
#include "RumboHeading.h"
#include "RumboMath.h"
#include "RumboOnlineCalibrator.h"
#include "RumboResult.h"

#ifdef __cplusplus
}
#endif

#endif

//------------------------------------------------------------------------------
// End of file
