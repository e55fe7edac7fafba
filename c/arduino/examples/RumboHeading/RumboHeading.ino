/*
 * RumboHeading: reads an HMC5883L magnetometer and an ADXL345 accelerometer over I2C
 * (the sensors of the CKDevices Mongoose and of many GY-series boards), calibrates the
 * magnetometer with the calibration in calibration.h (exported by
 * "rumbo export CAL.json --format c-header -o calibration.h") and prints the
 * tilt-compensated heading, degrees clockwise from north, 10 times a second.
 *
 * Axes: both sensors are read as x forward, y right, z down (NED); if your board mounts
 * them otherwise, change the sign or order in readVector() and keep the record sketch
 * (RumboRecord) and this one the same, since the calibration was fitted on those axes.
 */

#include <Wire.h>
#include <Rumbo.h>
#include "calibration.h"

const uint8_t magnetometerAddress = 0x1E;   // HMC5883L
const uint8_t accelerometerAddress = 0x53;  // ADXL345 (ALT ADDRESS low)
const float declinationDegrees = 0.0f;      // east positive: the local declination for true north

static void writeRegister(uint8_t address, uint8_t reg, uint8_t value) {
  Wire.beginTransmission(address);
  Wire.write(reg);
  Wire.write(value);
  Wire.endTransmission();
}

// Reads six bytes from reg on; bigEndian for the HMC5883L, little-endian for the ADXL345.
static bool readWords(uint8_t address, uint8_t reg, bool bigEndian, int16_t words[3]) {
  Wire.beginTransmission(address);
  Wire.write(reg);
  if (Wire.endTransmission() != 0 || Wire.requestFrom(address, (uint8_t) 6) != 6) {
    return false;
  }
  for (int i = 0; i < 3; i++) {
    uint8_t first = Wire.read();
    uint8_t second = Wire.read();
    words[i] = bigEndian ? (int16_t) ((first << 8) | second) : (int16_t) ((second << 8) | first);
  }
  return true;
}

static bool readMagnetometer(RumboVector *raw) {
  int16_t words[3];  // register order X, Z, Y
  if (!readWords(magnetometerAddress, 0x03, true, words)) {
    return false;
  }
  raw->axis.x = words[0];
  raw->axis.y = words[2];
  raw->axis.z = words[1];
  return true;
}

static bool readAccelerometer(RumboVector *specificForce) {
  int16_t words[3];
  if (!readWords(accelerometerAddress, 0x32, false, words)) {
    return false;
  }
  specificForce->axis.x = words[0];
  specificForce->axis.y = words[1];
  specificForce->axis.z = words[2];
  return true;
}

void setup() {
  Serial.begin(115200);
  Wire.begin();
  writeRegister(magnetometerAddress, 0x00, 0x18);    // 75 Hz, no averaging
  writeRegister(magnetometerAddress, 0x02, 0x00);    // continuous measurement
  writeRegister(accelerometerAddress, 0x31, 0x08);   // full resolution
  writeRegister(accelerometerAddress, 0x2D, 0x08);   // measure
}

void loop() {
  RumboVector raw, specificForce, calibrated;
  float magnetic, heading;
  if (readMagnetometer(&raw) && readAccelerometer(&specificForce) &&
      RumboCalibrationApply(&rumboCalibration, raw, &calibrated) == RumboResultOk) {
    RumboResult result = RumboHeadingTiltCompensated(specificForce, calibrated, RumboFrameNed, &magnetic);
    if (result == RumboResultOk && RumboHeadingTrue(magnetic, declinationDegrees, &heading) == RumboResultOk) {
      Serial.print("heading ");
      Serial.println(heading, 1);
    } else {
      Serial.println(RumboResultToString(result));  // keep the last good heading
    }
  }
  delay(100);
}
