/**
 * @file Rumbo.h
 * @brief Main header file for the Rumbo library: include this one file.
 */

#ifndef RUMBO_H
#define RUMBO_H

//------------------------------------------------------------------------------
// Includes

#include "RumboAttitude.h"
#include "RumboCalibration.h"
#include "RumboCoverage.h"
#include "RumboHeading.h"
#include "RumboMath.h"
#include "RumboOnlineCalibrator.h"
#include "RumboResult.h"

#endif

//------------------------------------------------------------------------------
// End of file
